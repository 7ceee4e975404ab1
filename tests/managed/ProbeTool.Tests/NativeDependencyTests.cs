using System.Diagnostics;
using System.Runtime.InteropServices;
using ProbeTool.Interop;

namespace ProbeTool.Tests;

/// <summary>A missing Debian package of the native library is reported at load by name.</summary>
public class NativeDependencyTests
{
    [Test]
    public void TheLoadersMessageBecomesTheLibraryAndItsPackage()
    {
        Assert.That(NativeDependencies.Explain("libmrcal.so.2: cannot open shared object file: No such file or directory"),
                    Is.EqualTo("libmrcal.so.2: not found: apt-get install libmrcal2"));
        Assert.That(NativeDependencies.Explain("/x/libprobetool.so: libopencv_core.so.406: cannot open shared object file: No such file or directory"),
                    Is.EqualTo("libopencv_core.so.406: not found: apt-get install libopencv-core406"));
        Assert.That(NativeDependencies.Explain("libfoo.so.7: cannot open shared object file"), Does.Contain("libfoo.so.7: not found"));
        Assert.That(NativeDependencies.Explain("invalid ELF header"), Is.Null);
    }

    [Test]
    public void EveryLibraryTheBuiltPluginNeedsHasAPackage()
    {
        // The plugin's NEEDED entries (objdump), beside the C runtime's, are all in the table.
        string lib = Path.Combine(TestSupport.RepoRoot, "build", "native", "libprobetool.so");
        var p = Process.Start(new ProcessStartInfo("objdump", $"-p \"{lib}\"") { RedirectStandardOutput = true })!;
        string dump = p.StandardOutput.ReadToEnd();
        p.WaitForExit();
        var needed = dump.Split('\n').Where(l => l.TrimStart().StartsWith("NEEDED")).Select(l => l.Split(' ', StringSplitOptions.RemoveEmptyEntries)[1]);
        string[] runtime = ["libstdc++.so.6", "libm.so.6", "libgcc_s.so.1", "libc.so.6", "ld-linux-x86-64.so.2"];
        Assert.That(needed.Except(runtime).Except(NativeDependencies.DebianPackages.Keys), Is.Empty);
    }

    [Test]
    public void ARealFailedLoadOfAnUnknownLibraryNamesIt()
    {
        using var dir = new TestSupport.TempDir();
        File.WriteAllText(dir.File("stub.c"), "int pt_stub(void) { return 1; }\n");
        File.WriteAllText(dir.File("user.c"), "int pt_stub(void); int pt_user(void) { return pt_stub(); }\n");
        void Cc(string args)
        {
            var cc = Process.Start(new ProcessStartInfo("cc", args) { WorkingDirectory = dir.Path, RedirectStandardError = true })!;
            string err = cc.StandardError.ReadToEnd();
            cc.WaitForExit();
            Assert.That(cc.ExitCode, Is.EqualTo(0), err);
        }
        Cc("-shared -fPIC -o libptmissing.so.7 -Wl,-soname,libptmissing.so.7 stub.c");
        Cc("-shared -fPIC -o libuser.so user.c ./libptmissing.so.7");
        File.Delete(dir.File("libptmissing.so.7"));
        var e = Assert.Throws<DllNotFoundException>(() => NativeLibrary.Load(dir.File("libuser.so")));
        TestContext.Out.WriteLine($"loader: {e!.Message}");
        Assert.That(NativeDependencies.Explain(e.Message), Does.StartWith("libptmissing.so.7: not found"));
    }
}
