// Embedding ProbeTool in a host app: the native light probe runs on its own worker over a recorded folder of
// frames (frames.json, camera.cameramodel, rig.json, as `probetool simulate` or a capture writes them); the
// render loop reads the newest snapshot without locks, uploads its maps into textures the app owns, and
// renders with them.
using System.Numerics;
using ProbeTool;
using ProbeTool.Rendering;
using Silk.NET.OpenGL;

if (args.Length < 1)
{
    Console.Error.WriteLine("usage: EmbeddingApp FRAMES_DIR [out.png]   (FRAMES_DIR: frames.json, camera.cameramodel, rig.json)");
    return 2;
}
string folder = args[0];
string output = args.Length > 1 ? args[1] : "embedding.png";

using var camera = CameraModel.Load(Path.Combine(folder, "camera.cameramodel"));
var rig = Rig.Load(Path.Combine(folder, "rig.json"));
using var probe = LightProbe.Open(folder, camera, rig, new LightProbeOptions { Probe = new ProbeOptions { EnvHeight = 64 } });
probe.WaitUntilDone(TimeSpan.FromMinutes(2)); // a recorded folder ends; a camera would run on
var snapshot = probe.Latest is { HasMap: true } s ? s
    : throw new InvalidOperationException($"no map: {probe.State} {probe.Error} {probe.Latest?.Reason}");

// The host's render thread: its own context and textures.
using var context = new GlContext(64, 64, visible: false);
GL gl = context.Gl;
uint envTexture = gl.GenTexture(), confidenceTexture = gl.GenTexture();
var uploader = new ProbeUploader(probe);
if (!uploader.UploadTo(gl, envTexture, confidenceTexture)) throw new InvalidOperationException("nothing uploaded");
gl.BindTexture(TextureTarget.Texture2D, envTexture);
gl.GetTexLevelParameter(TextureTarget.Texture2D, 0, GetTextureParameter.TextureWidth, out int texWidth);

// And the library's renderer, lit by the same probe: a mirror, a rough GGX and a diffuse sphere on the table.
using (var renderer = new IblRenderer(context, 320, 240))
{
    var eye = new Vec3(0.0, -0.6, 0.35);
    var pose = Pose.LookAt(eye, new Vec3(0, 0, 0.05), new Vec3(0, 0, 1));
    renderer.SetCamera(300, 300, 159.5, 119.5, 320, 240, 0.01, 10);
    renderer.SetPose(pose.Rotation, pose.Translation);
    new ProbeUploader(probe).ApplyTo(renderer);
    renderer.Film = Film.Srgb((float)(snapshot.ExposureS * snapshot.Gain)); // filmed like the camera that fed the probe
    renderer.AddObject(Mesh.Sphere(0.04f), Matrix4x4.CreateTranslation(-0.09f, 0, 0.04f), Material.MirrorOf(new Vector3(0.9f)));
    renderer.AddObject(Mesh.Sphere(0.04f), Matrix4x4.CreateTranslation(0, 0, 0.04f),
                       new Material { Mode = MaterialMode.Ggx, Albedo = new Vector3(0.9f), Roughness = 0.5f, Metallic = 1 });
    renderer.AddObject(Mesh.Sphere(0.04f), Matrix4x4.CreateTranslation(0.09f, 0, 0.04f), Material.DiffuseOf(new Vector3(0.8f)));
    byte[] rgb = renderer.RenderRgb();
    using var image = NativeImage.Create(320, 240, 3, ProbeTool.PixelType.U8);
    image.WriteBytes(rgb);
    image.Save(output);
}
gl.DeleteTexture(envTexture);
gl.DeleteTexture(confidenceTexture);

var stats = probe.Statistics;
string light = snapshot.Lights.Count > 0
    ? $"light {snapshot.Lights[0].Id} ({snapshot.Lights[0].Direction.X:F3}, {snapshot.Lights[0].Direction.Y:F3}, {snapshot.Lights[0].Direction.Z:F3})"
    : "no light";
Console.WriteLine($"snapshot {snapshot.Sequence}: {stats.Processed} frames of {folder} through the native probe, " +
                  $"state {snapshot.Result.StateName}, env {snapshot.EnvWidth}x{snapshot.EnvHeight} (texture width {texWidth}), " +
                  $"{snapshot.GgxLevels.Count} GGX levels, {light}, native {NativeVersion.Native}, wrote {output}");
return 0;
