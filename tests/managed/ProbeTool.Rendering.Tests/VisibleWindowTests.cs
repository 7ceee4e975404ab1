using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>The interactive path: a visible window, a render and a present.</summary>
public class VisibleWindowTests
{
    [Test]
    public void RenderAndPresentToAVisibleWindow()
    {
        using var context = new GlContext(200, 150, visible: true, title: "ProbeTool test");
        using var r = new IblRenderer(context, 100, 75);
        r.SetIrradianceSH(Scene.ConstantSh());
        r.AddObject(Mesh.Torus(0.2f, 0.05f), Matrix4x4.Identity, Material.DiffuseOf(Vector3.One));
        context.SetSwapInterval(0);
        byte[] rgb = r.RenderRgb();
        r.PresentToWindow();
        GlContext.PollEvents();
        Assert.That(context.ShouldClose, Is.False);
        Assert.That(context.IsKeyDown(256), Is.False);
        Assert.That(context.FramebufferSize, Is.EqualTo((200, 150)));
        Assert.That(rgb.Any(b => b > 0), "the torus is drawn");
    }
}
