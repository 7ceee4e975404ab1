namespace ProbeTool.Tests;

/// <summary>The embedding API: atomic snapshots, worker lifecycle, the studio-fed source against the truth.</summary>
[TestFixture]
public class LightProbeTests
{
    /// <summary>A snapshot whose every number is k: a torn read would mix two values of k.</summary>
    private static ProbeSnapshot Filled(int k, int envHeight = 16) =>
        new(0, k, Enumerable.Repeat((float)k, 2 * envHeight * envHeight * 3).ToArray(), 2 * envHeight, envHeight,
            Enumerable.Repeat((float)k, 2 * envHeight * envHeight).ToArray(), Enumerable.Repeat((float)k, 27).ToArray(),
            [new Light(new Vec3(0, 0, 1), Rgb.Gray(k), k % 10)]);

    private static void CheckConsistent(ProbeSnapshot s)
    {
        float k = (float)s.TimestampS;
        var env = s.Environment.Span;
        for (int i = 0; i < env.Length; i += 97) if (env[i] != k) Assert.Fail($"environment torn: {env[i]} in snapshot {k}");
        if (s.Sh9.Span[26] != k || s.Confidence.Span[^1] != k || s.Lights[0].Rgb.G != k)
            Assert.Fail($"snapshot {k} torn");
    }

    [Test]
    public void ConcurrentReadersNeverSeeATornOrOlderSnapshot()
    {
        using var probe = new LightProbe();
        const int writes = 4000;
        var stop = new ManualResetEventSlim();
        int reads = 0;
        Exception? failure = null;
        var readers = Enumerable.Range(0, 3).Select(_ => new Thread(() =>
        {
            try
            {
                long last = 0;
                while (!stop.IsSet)
                {
                    var s = probe.Latest;
                    if (s is null) continue;
                    CheckConsistent(s);
                    Assert.That(s.Sequence, Is.GreaterThanOrEqualTo(last), "a reader saw an older snapshot after a newer one");
                    last = s.Sequence;
                    Interlocked.Increment(ref reads);
                }
            }
            catch (Exception e) { failure = e; }
        })).ToList();
        readers.ForEach(t => t.Start());
        // Two writers racing: the newest sequence must win.
        var writers = Enumerable.Range(0, 2).Select(w => new Thread(() =>
        {
            for (int k = 1 + w; k <= writes; k += 2) probe.Publish(Filled(k));
        })).ToList();
        writers.ForEach(t => t.Start());
        writers.ForEach(t => t.Join());
        stop.Set();
        readers.ForEach(t => t.Join());
        Assert.That(failure, Is.Null, failure?.ToString());
        Assert.That(reads, Is.GreaterThan(100), "readers must actually have overlapped the writers");
        Assert.That(probe.Latest!.Sequence, Is.EqualTo(writes), "the newest publication is the latest");
        CheckConsistent(probe.Latest);
    }

    [Test]
    public void CreateCopiesTheCallersArrays()
    {
        var env = new float[2 * 4 * 4 * 3];
        var s = ProbeSnapshot.Create(0, env, 8, 4, null, new float[27], []);
        env[0] = 42;
        Assert.That(s.Environment.Span[0], Is.EqualTo(0f));
        Assert.Throws<ArgumentException>(() => ProbeSnapshot.Create(0, env, 8, 5, null, new float[27], []));
    }

    private sealed class CountingSource(int count, bool fail = false) : IProbeSource
    {
        private int k;
        public bool Disposed;
        public ProbeSnapshot? Next(CancellationToken token)
        {
            token.ThrowIfCancellationRequested();
            if (k == count) { if (fail) throw new InvalidOperationException("camera unplugged"); return null; }
            Thread.Sleep(1);
            return Filled(++k);
        }
        public void Dispose() => Disposed = true;
    }

    [Test]
    public void WorkerPublishesTheSourceAndStopsAtItsEnd()
    {
        using var probe = new LightProbe();
        var source = new CountingSource(20);
        probe.Start(source);
        Assert.Throws<InvalidOperationException>(() => probe.Start(new CountingSource(1)));
        var deadline = DateTime.UtcNow.AddSeconds(5);
        while (probe.State != LightProbeState.Stopped && DateTime.UtcNow < deadline) Thread.Sleep(5);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Stopped));
        Assert.That(probe.Latest!.TimestampS, Is.EqualTo(20));
        probe.Stop();
        Assert.That(source.Disposed, Is.True);
    }

    [Test]
    public void AFailingSourceFaultsAndKeepsTheLastGoodSnapshot()
    {
        using var probe = new LightProbe();
        probe.Start(new CountingSource(3, fail: true));
        var deadline = DateTime.UtcNow.AddSeconds(5);
        while (probe.State != LightProbeState.Faulted && DateTime.UtcNow < deadline) Thread.Sleep(5);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Faulted));
        Assert.That(probe.Error, Is.InstanceOf<InvalidOperationException>());
        Assert.That(probe.Latest!.TimestampS, Is.EqualTo(3));
    }

    [Test]
    public void StudioSourceFindsTheSunWhereTheStudioPutIt()
    {
        string hdri = TestSupport.RequireHdri("city.exr");
        using var probe = new LightProbe();
        var source = new StudioProbeSource(hdri, exposureS: 0.004, width: 320, envHeight: 64);
        var truth = source.Studio.DominantLight();
        probe.Start(source);
        var s = probe.WaitForNewer(0, TimeSpan.FromSeconds(20));
        probe.Stop();
        Assert.That(s, Is.Not.Null, probe.Error?.ToString());
        Assert.That((s!.EnvWidth, s.EnvHeight, s.Sh9.Length), Is.EqualTo((128, 64, 27)));
        double cos = s.Lights[0].Direction.Dot(truth.Direction);
        double angle = Math.Acos(Math.Clamp(cos, -1, 1)) * 180 / Math.PI;
        TestContext.Out.WriteLine($"brightest texel of the unwrapped LDR map is {angle:F2} deg from the studio's sun");
        // A 64-row map has 2.8 deg texels, and the clipped sun spreads over a few of them: 6 deg.
        Assert.That(angle, Is.LessThan(6));
    }
}
