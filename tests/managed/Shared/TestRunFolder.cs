using NUnit.Framework.Interfaces;

namespace ProbeTool.TestSupport
{
    /// <summary>
    /// The scratch folder of this test process: TMPDIR/probetool-tests-PID-GUID, made on first use. Two suites at once
    /// (two checkouts, or one tree twice) never share a fixture folder, so neither deletes the other's files. Linked into
    /// the test projects; <see cref="TestRunFolderCleanup"/> deletes it when the assembly's tests are done.
    /// </summary>
    internal static class TestRunFolder
    {
        private static readonly Lazy<string> s_root = new(() =>
            Directory.CreateDirectory(System.IO.Path.Combine(System.IO.Path.GetTempPath(),
                                                             $"probetool-tests-{Environment.ProcessId}-{Guid.NewGuid():N}")).FullName);

        /// <summary>The process's folder (created).</summary>
        public static string Root => s_root.Value;

        /// <summary>A path under <see cref="Root"/> (not created).</summary>
        public static string Path(params string[] parts) => System.IO.Path.Combine([Root, .. parts]);

        /// <summary>A fresh, empty folder under <see cref="Root"/>.</summary>
        public static string Fresh(params string[] parts)
        {
            string dir = Path(parts);
            if (Directory.Exists(dir)) Directory.Delete(dir, true);
            return Directory.CreateDirectory(dir).FullName;
        }

        /// <summary>Deletes the folder after a run that passed; after a failure it stays to be looked at, and says where.</summary>
        internal static void Finish(bool passed)
        {
            if (!s_root.IsValueCreated) return;
            if (!passed)
            {
                TestContext.Progress.WriteLine($"test files kept for a look: {Root}");
                return;
            }
            try { Directory.Delete(Root, recursive: true); }
            catch (IOException) { }
            catch (UnauthorizedAccessException) { }
        }
    }
}

/// <summary>Outside any namespace, so it wraps every fixture of the assembly: the run's folder goes at its end.</summary>
[SetUpFixture]
public sealed class TestRunFolderCleanup
{
    [OneTimeTearDown]
    public void DeleteTheRunsFolder() =>
        ProbeTool.TestSupport.TestRunFolder.Finish(TestContext.CurrentContext.Result.Outcome.Status is not TestStatus.Failed);
}
