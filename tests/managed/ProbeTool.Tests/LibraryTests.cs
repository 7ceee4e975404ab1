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

    // Sizes and offsets of every mirror: StructLayoutTests, against the compiler's table.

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
        Assert.That(rig.SphereFresnel, Is.EqualTo(1));  // a real chrome ball: Schlick's rise toward the rim
        // The second ball's default (a C# constant: a record's optional parameter) is the native one.
        Assert.That(new SecondSphere(new Vec3(-0.12, 0, 0.05), 0.03, Rgb.Gray(0.8)).Fresnel, Is.EqualTo(rig.SphereFresnel));
        Assert.That(StudioOptions.IdealRig(), Is.EqualTo(rig with { SphereFresnel = 0 }));  // the studio of before: a constant mirror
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
