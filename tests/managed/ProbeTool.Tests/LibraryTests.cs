using System.Diagnostics;
using System.Reflection;
using System.Runtime.CompilerServices;
using System.Runtime.Loader;
using System.Runtime.InteropServices;
using ProbeTool.Interop;

namespace ProbeTool.Tests;

public class LibraryTests
{
    [Test]
    public void NativeMajorVersionMatchesTheBindings()
    {
        Version v = NativeVersion.Native;
        Assert.That(v.Major, Is.EqualTo(NativeVersion.ExpectedMajor));
        Assert.That(v.Minor, Is.GreaterThanOrEqualTo(NativeVersion.HeaderMinor));
    }

    [Test]
    public void ResolverLoadsTheBuildTreesLibrary()
    {
        if (Environment.GetEnvironmentVariable(NativeLibraryInfo.PathEnvironmentVariable) is { Length: > 0 } env)
            Assert.Ignore($"{NativeLibraryInfo.PathEnvironmentVariable}={env} overrides the build tree");
        string expected = Path.Combine(TestSupport.RepoRoot, "build", "native", "libprobetool.so");
        Assert.That(NativeLibraryInfo.LoadedPath, Is.EqualTo(expected));
        Assert.That(NativeLibraryInfo.FoundBy, Is.EqualTo("build tree"));
        Assert.That(NativeLibraryInfo.SearchLog.Last(), Does.EndWith(": loaded"));
    }

    [Test]
    public void LoadedLibraryIsTheOneThePInvokesUse()
    {
        // The resolver's path is the one the process mapped for the P/Invokes.
        NativeImage.Create(1, 1, 1, PixelType.U8).Dispose();
        string maps = File.ReadAllText("/proc/self/maps");
        Assert.That(maps, Does.Contain(NativeLibraryInfo.LoadedPath));
    }

    [Test]
    public void WrongNativeMajorVersionThrowsTheVersionException()
    {
        // A stand-in libprobetool of major 1, loaded by a fresh copy of the bindings in their own
        // load context (this process's copy has already loaded the real one).
        using var tmp = new TestSupport.TempDir();
        File.WriteAllText(tmp.File("fake.c"), "void pt_version(int* a, int* b, int* c) { if (a) *a = 1; if (b) *b = 2; if (c) *c = 3; }\n");
        string lib = tmp.File("libprobetool.so");
        try
        {
            using var gcc = Process.Start(new ProcessStartInfo("cc", ["-shared", "-fPIC", "-o", lib, tmp.File("fake.c")]) { RedirectStandardError = true })!;
            gcc.WaitForExit();
            if (gcc.ExitCode != 0)
                Assert.Ignore("cc could not build the stand-in library: " + gcc.StandardError.ReadToEnd());
        }
        catch (System.ComponentModel.Win32Exception)
        {
            Assert.Ignore("no C compiler (cc) to build the stand-in library");
        }

        var alc = new AssemblyLoadContext("probetool-version-test", isCollectible: true);
        string? saved = Environment.GetEnvironmentVariable(NativeLibraryInfo.PathEnvironmentVariable);
        Environment.SetEnvironmentVariable(NativeLibraryInfo.PathEnvironmentVariable, tmp.Path);
        try
        {
            var bindings = alc.LoadFromAssemblyPath(typeof(NativeImage).Assembly.Location);
            var ensureLoaded = bindings.GetType("ProbeTool.NativeLibraryInfo")!.GetMethod(nameof(NativeLibraryInfo.EnsureLoaded))!;
            var e = Assert.Throws<TargetInvocationException>(() => ensureLoaded.Invoke(null, null))!.InnerException!;
            Assert.That(e.GetType().FullName, Is.EqualTo(typeof(ProbeToolVersionException).FullName));
            Assert.That(e.Message, Does.Contain("1.2.3").And.Contain(lib).And.Contain($"major version {NativeVersion.ExpectedMajor}"));

            // A P/Invoke through the resolver gets the same exception, not a TypeInitializationException.
            var create = bindings.GetType("ProbeTool.NativeImage")!.GetMethod(nameof(NativeImage.Create))!;
            var e2 = Assert.Throws<TargetInvocationException>(() => create.Invoke(null, [1, 1, 1, Enum.ToObject(bindings.GetType("ProbeTool.PixelType")!, 0)]))!.InnerException!;
            Assert.That(e2.GetType().FullName, Is.EqualTo(typeof(ProbeToolVersionException).FullName));
        }
        finally
        {
            Environment.SetEnvironmentVariable(NativeLibraryInfo.PathEnvironmentVariable, saved);
            alc.Unload();
        }
    }

    [Test]
    public void StatusNamesMatchTheNativeOnes()
    {
        foreach (PtStatus s in Enum.GetValues<PtStatus>())
            Assert.That(NativeMethods.StatusName(s), Is.EqualTo(ProbeToolException.StatusName((ProbeToolStatus)s)));
    }

    // Sizes and offsets of the C structs on x86-64 Linux (gcc), which the mirrors must match.
    [TestCase(typeof(PtImageInfo), 16)]
    [TestCase(typeof(PtLoadReport), 40)]
    [TestCase(typeof(PtCameraDesc), 656)]
    [TestCase(typeof(PtPose), 96)]
    [TestCase(typeof(PtRig), 112)]
    [TestCase(typeof(PtResponse), 16)]
    [TestCase(typeof(PtStudioOptions), 312)]
    [TestCase(typeof(PtCalibrateReflectanceOptions), 16)]
    [TestCase(typeof(PtCalibrateReflectanceResult), 144)]
    [TestCase(typeof(PtSequenceOptions), 136)]
    [TestCase(typeof(PtUnwrapOptions), 48)]
    [TestCase(typeof(PtSecondSphere), 72)]
    [TestCase(typeof(PtLightNearField), 72)]
    [TestCase(typeof(PtPointLight), 56)]
    public void StructMirrorsHaveTheCSize(Type type, int size)
    {
        Assert.That(Marshal.SizeOf(type), Is.EqualTo(size));
        var sizeOf = typeof(Unsafe).GetMethod(nameof(Unsafe.SizeOf))!.MakeGenericMethod(type);
        Assert.That(sizeOf.Invoke(null, null), Is.EqualTo(size));
    }

    [TestCase(typeof(PtRig), "sphere_fresnel", 104)]
    [TestCase(typeof(PtStudioOptions), "rig", 32)]
    [TestCase(typeof(PtStudioOptions), "gain", 176)]
    [TestCase(typeof(PtStudioOptions), "response", 184)]
    [TestCase(typeof(PtStudioOptions), "supersampling", 216)]
    [TestCase(typeof(PtStudioOptions), "mirror_reflects_table", 224)]
    [TestCase(typeof(PtStudioOptions), "support", 228)]
    [TestCase(typeof(PtStudioOptions), "support_radius_m", 232)]
    [TestCase(typeof(PtStudioOptions), "support_albedo", 240)]
    [TestCase(typeof(PtStudioOptions), "camera_body", 264)]
    [TestCase(typeof(PtStudioOptions), "vignetting", 272)]
    [TestCase(typeof(PtStudioOptions), "white_balance_period_frames", 296)]
    [TestCase(typeof(PtStudioOptions), "motion_blur", 304)]
    [TestCase(typeof(PtCalibrateReflectanceResult), "view_spread", 104)]
    [TestCase(typeof(PtCalibrateReflectanceResult), "response_source", 136)]
    [TestCase(typeof(PtSequenceOptions), "seed", 120)]
    [TestCase(typeof(PtSequenceOptions), "truth_env_height", 128)]
    [TestCase(typeof(PtSequenceOptions), "jpeg_quality", 132)]
    [TestCase(typeof(PtUnwrapOptions), "exposure_s", 24)]
    [TestCase(typeof(PtCameraDesc), "width", 648)]
    [TestCase(typeof(PtLoadReport), "negative_count", 8)]
    public void StructMirrorsHaveTheCOffsets(Type type, string field, int offset)
    {
        Assert.That((int)Marshal.OffsetOf(type, field), Is.EqualTo(offset));
    }

    [Test]
    public void DefaultsComeFromTheNativeDefaults()
    {
        var cam = CameraDescription.Defaults();
        Assert.That((cam.Width, cam.Height), Is.EqualTo((1280, 720)));
        Assert.That(cam.LensModel, Is.EqualTo("LENSMODEL_PINHOLE"));
        Assert.That(cam.HorizontalFovDeg, Is.EqualTo(60).Within(1e-9));

        var rig = Rig.Defaults();
        Assert.That(rig.MarkerFamily, Is.EqualTo("tag36h11"));
        Assert.That(rig.MarkerId, Is.EqualTo(0));
        Assert.That(rig.MarkerSizeM, Is.EqualTo(0.10));
        Assert.That(rig.SphereRadiusM, Is.EqualTo(0.03));
        Assert.That(rig.SphereCenterM, Is.EqualTo(new Vec3(0.12, 0, 0.05)));
        Assert.That(rig.SphereFresnel, Is.EqualTo(0));  // a chrome ball: constant reflectance
        Assert.That(new Rig(), Is.EqualTo(rig));
        Assert.That(new StudioOptions().Rig, Is.EqualTo(rig));
        Assert.That(new StudioOptions().HdriPath, Is.Null);
        Assert.That(new UnwrapOptions().EnvHeight, Is.GreaterThan(0));
        Assert.That(new SequenceOptions().FrameCount, Is.GreaterThan(0));
    }

    [Test]
    public void BlackGlossyRigRoundTripsThroughRigJson()
    {
        using var tmp = new TestSupport.TempDir();
        var black = Rig.Defaults() with { SphereReflectance = Rgb.Gray(0.04), SphereFresnel = 1 };
        black.Save(tmp.File("rig.json"));
        Assert.That(File.ReadAllText(tmp.File("rig.json")), Does.Contain("\"fresnel\""));
        Assert.That(Rig.Load(tmp.File("rig.json")), Is.EqualTo(black));
        var e = Assert.Throws<ProbeToolFormatException>(() => (black with { SphereFresnel = 1.5 }).Save(tmp.File("bad.json")))!;
        Assert.That(e.Message, Does.Contain("sphere.fresnel"));
    }
}
