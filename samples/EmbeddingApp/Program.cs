// Embedding ProbeTool in a host app: a light probe runs on its own thread; the render loop reads the
// newest snapshot without locks, uploads its maps into textures the app owns, and renders with them.
using System.Numerics;
using ProbeTool;
using ProbeTool.Rendering;
using Silk.NET.OpenGL;

string hdri = args.Length > 0 ? args[0] : "/usr/share/blender/datafiles/studiolights/world/city.exr";
string output = args.Length > 1 ? args[1] : "embedding.png";

using var probe = new LightProbe();
var source = new StudioProbeSource(hdri, exposureS: 0, width: 320, envHeight: 64); // a camera source later
float exposure = (float)source.ExposureS;
probe.Start(source);
var snapshot = probe.WaitForNewer(0, TimeSpan.FromSeconds(30))
               ?? throw new InvalidOperationException($"no snapshot: {probe.State} {probe.Error?.Message}");

// The host's render thread: its own context and textures.
using var context = new GlContext(64, 64, visible: false);
GL gl = context.Gl;
uint envTexture = gl.GenTexture(), confidenceTexture = gl.GenTexture();
var uploader = new ProbeUploader(probe);
if (!uploader.UploadTo(gl, envTexture, confidenceTexture)) throw new InvalidOperationException("nothing uploaded");
gl.BindTexture(TextureTarget.Texture2D, envTexture);
gl.GetTexLevelParameter(TextureTarget.Texture2D, 0, GetTextureParameter.TextureWidth, out int texWidth);

// And the library's renderer, lit by the same probe: a mirror sphere and a diffuse one on the table.
using (var renderer = new IblRenderer(context, 320, 240))
{
    var eye = new Vec3(0.0, -0.6, 0.35);
    var pose = Pose.LookAt(eye, new Vec3(0, 0, 0.05), new Vec3(0, 0, 1));
    renderer.SetCamera(300, 300, 159.5, 119.5, 320, 240, 0.01, 10);
    renderer.SetPose(pose.Rotation, pose.Translation);
    new ProbeUploader(probe).ApplyTo(renderer);
    renderer.Film = Film.Srgb(exposure); // filmed like the camera that fed the probe
    renderer.AddObject(Mesh.Sphere(0.05f), Matrix4x4.CreateTranslation(-0.06f, 0, 0.05f), Material.MirrorOf(new Vector3(0.9f)));
    renderer.AddObject(Mesh.Sphere(0.05f), Matrix4x4.CreateTranslation(0.06f, 0, 0.05f), Material.DiffuseOf(new Vector3(0.8f)));
    byte[] rgb = renderer.RenderRgb();
    using var image = NativeImage.Create(320, 240, 3, ProbeTool.PixelType.U8);
    image.WriteBytes(rgb);
    image.Save(output);
}
gl.DeleteTexture(envTexture);
gl.DeleteTexture(confidenceTexture);
probe.Stop();

var light = snapshot.Lights[0];
Console.WriteLine($"snapshot {snapshot.Sequence}: env {snapshot.EnvWidth}x{snapshot.EnvHeight} (texture width {texWidth}), " +
                  $"light ({light.Direction.X:F3}, {light.Direction.Y:F3}, {light.Direction.Z:F3}), native {NativeVersion.Native}, wrote {output}");
