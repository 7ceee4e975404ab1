using System.Runtime.InteropServices;

namespace ProbeTool.Tests;

/// <summary>
/// The soak through the embedding API (docs/reliability.md#soak): <see cref="LightProbe"/> in push mode, fed the
/// realistic studio's views one at a time (each waited for, so none is dropped and the run is deterministic).
/// Resident memory and the managed heap stay flat after warm-up, the process holds as many open files and threads
/// after <see cref="LightProbe.Dispose"/> as before, and the map equals a short run's over the same views.
/// PROBETOOL_SOAK_FRAMES sets the length (default 400; the documented run 10000); PROBETOOL_SOAK_CSV=PREFIX writes
/// PREFIX-managed.csv with frame,rss_kib,fds,threads,managed_kib,gc_committed_kib,malloc_in_use_kib,malloc_held_kib every
/// 50 frames: the last three split resident memory into the GC's committed heaps and glibc's malloc (the native library's
/// and the runtime's own native allocations), so a rise can be told apart.
/// </summary>
[NonParallelizable]
public partial class SoakTests
{
    // glibc's struct mallinfo2 (glibc 2.33+): every field a size_t, summed over all arenas.
    [StructLayout(LayoutKind.Sequential)]
    private struct MallInfo2
    {
        public nuint Arena, OrdBlks, SmBlks, HBlks, HBlkHd, UsmBlks, FsmBlks, UordBlks, FordBlks, KeepCost;
    }

    [LibraryImport("libc", EntryPoint = "mallinfo2")]
    private static partial MallInfo2 MallInfo();

    private const int W = 320, H = 240, Views = 8;

    [Test]
    public void PushModeHasFlatMemoryNoLeaksAndTheShortRunsMap()
    {
        string? framesEnv = Environment.GetEnvironmentVariable("PROBETOOL_SOAK_FRAMES");
        int frames = framesEnv is null ? 400 : Math.Max(100, int.Parse(framesEnv));
        using var camera = CameraModel.Create(CameraDescription.FromFov(W, H, 60));
        var options = new StudioOptions { HdriPath = TestSupport.RequireHdri("courtyard.exr") };
        var rig = options.Rig;
        var views = new List<byte[]>();
        using (var studio = Studio.Create(options, camera))
            for (int i = 0; i < Views; i++)
            {
                // Along a short arc around the rig, as the native soak films it.
                double a = -0.3 + 0.6 * i / (Views - 1);
                var eye = new Vec3(0.06 + 0.45 * Math.Sin(a), -0.45 * Math.Cos(a), 0.33);
                using var frame = studio.Render(Pose.LookAt(eye, new Vec3(0.06, 0, 0.02), new Vec3(0, 0, 1)), 0.85, (ulong)(1 + i));
                views.Add(frame.ReadBytes());
            }
        List<string> filesBefore = OpenFiles();

        ProbeSnapshot shortRun = Run(camera, rig, views, Views, null);
        string? csvPrefix = Environment.GetEnvironmentVariable("PROBETOOL_SOAK_CSV");
        // Flushed at every row, so a long run stopped early still leaves its curve.
        using var csv = csvPrefix is null ? null : new StreamWriter(csvPrefix + "-managed.csv") { AutoFlush = true };
        csv?.WriteLine("frame,rss_kib,fds,threads,managed_kib,gc_committed_kib,malloc_in_use_kib,malloc_held_kib");
        // Warm-up: the first fifth, at least 100 frames, ending at a sample.
        int warmUp = Math.Max(100, frames / 5 / 50 * 50);
        long rssAfterWarmUp = 0, rssPeak = 0, managedAfterWarmUp = 0, managedPeak = 0;
        int ourThreadsRunning = 0;
        ProbeSnapshot longRun = Run(camera, rig, views, frames, processed =>
        {
            if (processed % 50 != 0) return;
            // A full collection first: what is left is what the run holds, not garbage waiting for the GC.
            GC.Collect();
            GC.WaitForPendingFinalizers();
            long rss = RssKib(), managed = GC.GetTotalMemory(true) / 1024;
            ourThreadsRunning = Math.Max(ourThreadsRunning, OurThreads().Count);
            if (csv is not null)
            {
                // Only when charting: the suite's run measures exactly what it did before these columns.
                MallInfo2 heap = MallInfo();
                // In use: chunks handed out plus mmapped blocks; held: the arenas' size from the system plus mmapped blocks.
                ulong inUse = (heap.UordBlks + heap.HBlkHd) / 1024, held = (heap.Arena + heap.HBlkHd) / 1024;
                long gcCommitted = GC.GetGCMemoryInfo().TotalCommittedBytes / 1024;
                csv.WriteLine($"{processed},{rss},{Count("/proc/self/fd")},{Count("/proc/self/task")},{managed},{gcCommitted},{inUse},{held}");
            }
            if (processed <= warmUp) (rssAfterWarmUp, managedAfterWarmUp) = (rss, managed);
            else (rssPeak, managedPeak) = (Math.Max(rssPeak, rss), Math.Max(managedPeak, managed));
        });
        csv?.Dispose();  // opened after filesBefore was listed

        long rssGrowth = Math.Max(0, rssPeak - rssAfterWarmUp);
        double growth = 1000.0 * rssGrowth / (frames - warmUp);
        TestContext.Out.WriteLine($"soak managed: {frames} frames, rss after warm-up {rssAfterWarmUp} KiB, peak after {rssPeak} KiB, " +
                                  $"growth {growth:F1} KiB per 1000 frames; managed heap {managedAfterWarmUp} -> peak {managedPeak} KiB");
        Assert.That(longRun.Statistics, Is.EqualTo(new LightProbeStatistics(frames, frames, 0)));
        // 1 MiB per 1,000 frames, plus 4 MiB for the GC's own heaps, which the runtime grows and trims as it likes
        // (measured: +-1.3 MiB between samples of a flat 400-frame run). A frame (225 KiB) or a snapshot kept per
        // frame would add more than 60 MiB by frame 400.
        Assert.That(rssGrowth, Is.LessThan(4096 + 1024.0 * (frames - warmUp) / 1000), "resident KiB growth after warm-up");
        // After a full collection the heap holds the latest snapshot and the views, not a growing list of snapshots.
        Assert.That(managedPeak - managedAfterWarmUp, Is.LessThan(8 * 1024), "managed heap KiB growth after warm-up");
        // Files, not the runtime's own descriptors (two assemblies more, loaded on first use, in a run alone).
        Assert.That(OpenFiles(), Is.EqualTo(filesBefore), "open files after Dispose");
        // While running, the native worker and the pump are there under their names: the check after Dispose sees them.
        Assert.That(ourThreadsRunning, Is.GreaterThanOrEqualTo(2), "named threads while running (the worker, the pump)");
        // Our threads by name (the native worker, the snapshot pump): the runtime's own pool grows and shrinks as it likes
        // (one more thread-pool worker after a loaded run), so the process's total is no measure of a leak.
        Assert.That(OurThreads(), Is.Empty, "threads after Dispose (the pump and the native worker joined)");
        AssertSameMap(shortRun, longRun);
    }

    // Pushes `frames` frames (the views in turn), waiting for each one's snapshot; onProcessed(n) after the n-th.
    private static ProbeSnapshot Run(CameraModel camera, Rig rig, List<byte[]> views, int frames, Action<int>? onProcessed)
    {
        using var probe = LightProbe.ForPushedFrames(camera, rig);
        ProbeSnapshot? last = null;
        for (int i = 0; i < frames; i++)
        {
            probe.Push(views[i % views.Count], W, H, 3 * W, PushPixelFormat.Rgb8, 0.85, 1, i / 30.0);
            last = probe.WaitForNewer(last?.Sequence ?? 0, TimeSpan.FromSeconds(60))
                   ?? throw new AssertionException($"no snapshot for frame {i} within 60 s: {probe.Error}");
            onProcessed?.Invoke(i + 1);
        }
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Running), probe.Error);
        return last!;
    }

    // Median relative difference < 2 % over the texels both runs saw (the accumulator's mean of identical inputs).
    private static void AssertSameMap(ProbeSnapshot shortRun, ProbeSnapshot longRun)
    {
        Assert.That(shortRun.HasMap, Is.True, "the short run built no map: the scene does not give the probe a pose");
        Assert.That(longRun.Environment.Length, Is.EqualTo(shortRun.Environment.Length));
        var a = shortRun.Environment.Span;
        var b = longRun.Environment.Span;
        var ca = shortRun.Confidence.Span;
        var cb = longRun.Confidence.Span;
        var rel = new List<double>();
        for (int t = 0; t < ca.Length; t++)
        {
            if (!(ca[t] > 0 && cb[t] > 0)) continue;
            for (int c = 0; c < 3; c++)
                rel.Add(Math.Abs(a[3 * t + c] - b[3 * t + c]) / Math.Max(1e-3, Math.Abs(a[3 * t + c])));
        }
        Assert.That(rel, Is.Not.Empty);
        rel.Sort();
        Assert.That(rel[rel.Count / 2], Is.LessThan(0.02), "median relative difference from the short run's map");
    }

    private static int Count(string dir) => Directory.EnumerateFileSystemEntries(dir).Count();

    // What the process's descriptors point at, files only (sorted): the runtime's anon_inode, pipe and socket
    // descriptors come and go with its own machinery, and it keeps each managed assembly it loads on first use open.
    private static List<string> OpenFiles() =>
        Directory.EnumerateFileSystemEntries("/proc/self/fd")
                 .Select(fd => { try { return new FileInfo(fd).LinkTarget ?? ""; } catch (IOException) { return ""; } })
                 .Where(target => target.StartsWith('/') && !target.StartsWith("/proc/") && !target.EndsWith(".dll"))
                 .Order()
                 .ToList();

    // The names the library gives its threads: "pt live probe", "pt source" (native) and the pump's
    // "ProbeTool light probe snapshots", which Linux cuts to 15 characters.
    private static List<string> OurThreads() =>
        Directory.EnumerateDirectories("/proc/self/task")
                 .Select(task => { try { return File.ReadAllText(Path.Combine(task, "comm")).Trim(); } catch (IOException) { return ""; } })
                 .Where(name => name.StartsWith("pt ") || name.StartsWith("ProbeTool light"))
                 .ToList();

    private static long RssKib()
    {
        foreach (string line in File.ReadLines("/proc/self/status"))
            if (line.StartsWith("VmRSS:", StringComparison.Ordinal))
                return long.Parse(line.Split(' ', StringSplitOptions.RemoveEmptyEntries)[1]);
        throw new InvalidOperationException("no VmRSS in /proc/self/status");
    }
}
