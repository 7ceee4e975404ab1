namespace ProbeTool;

/// <summary>State of a <see cref="LightProbe"/>.</summary>
public enum LightProbeState
{
    /// <summary>Not started, or stopped.</summary>
    Stopped,
    /// <summary>Started; no snapshot yet.</summary>
    Starting,
    /// <summary>Publishing snapshots.</summary>
    Running,
    /// <summary>The source threw; <see cref="LightProbe.Error"/> says what. The last good snapshot stays readable.</summary>
    Faulted,
}

/// <summary>
/// One consistent state of the light probe. Immutable: the arrays are exposed read-only and never written
/// after publication, so a reader holding a snapshot sees all of its fields from the same measurement.
/// </summary>
/// <param name="Sequence">Increasing number given by <see cref="LightProbe.Publish"/> (1 for the first).</param>
/// <param name="TimestampS">Capture time of the frame it came from, seconds (source's clock).</param>
/// <param name="Environment">World map, equirectangular in M (DESIGN.md), linear RGB, EnvWidth x EnvHeight x 3.</param>
/// <param name="EnvWidth">Map width (2 x EnvHeight).</param>
/// <param name="EnvHeight">Map height.</param>
/// <param name="Confidence">Per-texel confidence in [0,1], EnvWidth x EnvHeight (empty if the source has none).</param>
/// <param name="Sh9">Radiance SH9, 9 RGB triples in the renderer's order.</param>
/// <param name="Lights">Lights that cast shadows, brightest first.</param>
public sealed record ProbeSnapshot(long Sequence, double TimestampS, ReadOnlyMemory<float> Environment, int EnvWidth, int EnvHeight,
                                   ReadOnlyMemory<float> Confidence, ReadOnlyMemory<float> Sh9, IReadOnlyList<Light> Lights)
{
    /// <summary>Builds a snapshot, copying the arrays so that later writes by the caller cannot reach it.</summary>
    public static ProbeSnapshot Create(double timestampS, float[] environment, int envWidth, int envHeight, float[]? confidence,
                                       float[] sh9, IEnumerable<Light> lights)
    {
        if (envWidth != 2 * envHeight || environment.Length != envWidth * envHeight * 3)
            throw new ArgumentException($"environment must be a 2:1 RGB map, got {envWidth}x{envHeight} with {environment.Length} floats");
        if (confidence is not null && confidence.Length != envWidth * envHeight)
            throw new ArgumentException($"confidence needs {envWidth * envHeight} floats, got {confidence.Length}");
        if (sh9.Length != 27) throw new ArgumentException($"SH9 RGB needs 27 floats, got {sh9.Length}");
        return new ProbeSnapshot(0, timestampS, (float[])environment.Clone(), envWidth, envHeight,
                                 confidence is null ? ReadOnlyMemory<float>.Empty : (float[])confidence.Clone(),
                                 (float[])sh9.Clone(), lights.ToArray());
    }
}

/// <summary>
/// Something that measures the light: each call of <see cref="Next"/> blocks until the next measurement
/// (a camera frame unwrapped, merged, projected) and returns it, or null at the end of the source.
/// Called on the probe's worker thread only. The studio feeds one today (<see cref="StudioProbeSource"/>);
/// the native probe pipeline can implement this interface the same way.
/// </summary>
public interface IProbeSource : IDisposable
{
    /// <summary>The next snapshot (its Sequence is ignored), or null when the source has no more.</summary>
    ProbeSnapshot? Next(CancellationToken cancellationToken);
}

/// <summary>
/// The embedding API: a light probe that runs a source on a worker thread and holds the newest snapshot.
/// <see cref="Latest"/> may be read from any thread at any time, without locks and without tearing: a
/// snapshot is immutable and is swapped in whole (an atomic reference write). Publishing is lock-free too,
/// and a snapshot never replaces a newer one.
/// </summary>
public sealed class LightProbe : IDisposable
{
    private ProbeSnapshot? latest;
    private long sequence;
    private int state = (int)LightProbeState.Stopped;
    private Thread? worker;
    private CancellationTokenSource? cts;
    private IProbeSource? source;
    private readonly object lifecycle = new();

    /// <summary>The newest snapshot, or null before the first. Any thread.</summary>
    public ProbeSnapshot? Latest => Volatile.Read(ref latest);

    /// <summary>The state. Any thread.</summary>
    public LightProbeState State => (LightProbeState)Volatile.Read(ref state);

    /// <summary>What stopped the source when <see cref="State"/> is <see cref="LightProbeState.Faulted"/>.</summary>
    public Exception? Error { get; private set; }

    /// <summary>Raised on the publishing thread after each new snapshot; keep handlers short.</summary>
    public event Action<ProbeSnapshot>? Updated;

    /// <summary>
    /// Publishes a snapshot (from a source, or from the host itself): gives it the next sequence number
    /// and makes it <see cref="Latest"/> unless a newer one got there first. Any thread. Returns the published snapshot.
    /// </summary>
    public ProbeSnapshot Publish(ProbeSnapshot snapshot)
    {
        ArgumentNullException.ThrowIfNull(snapshot);
        var numbered = snapshot with { Sequence = Interlocked.Increment(ref sequence) };
        while (true)
        {
            var current = Volatile.Read(ref latest);
            if (current is not null && current.Sequence > numbered.Sequence) return numbered; // a newer one won
            if (Interlocked.CompareExchange(ref latest, numbered, current) == current) break;
        }
        Updated?.Invoke(numbered);
        return numbered;
    }

    /// <summary>Starts a worker thread that publishes every snapshot of <paramref name="probeSource"/>; the probe owns the source.</summary>
    /// <exception cref="InvalidOperationException">Already running.</exception>
    public void Start(IProbeSource probeSource)
    {
        ArgumentNullException.ThrowIfNull(probeSource);
        lock (lifecycle)
        {
            if (worker is not null) throw new InvalidOperationException("the probe is already running; Stop() it first");
            source = probeSource;
            cts = new CancellationTokenSource();
            Error = null;
            Volatile.Write(ref state, (int)LightProbeState.Starting);
            var token = cts.Token;
            worker = new Thread(() => Run(probeSource, token)) { IsBackground = true, Name = "ProbeTool light probe" };
            worker.Start();
        }
    }

    private void Run(IProbeSource s, CancellationToken token)
    {
        try
        {
            while (!token.IsCancellationRequested)
            {
                var next = s.Next(token);
                if (next is null) break;
                Publish(next);
                Volatile.Write(ref state, (int)LightProbeState.Running);
            }
            Volatile.Write(ref state, (int)LightProbeState.Stopped);
        }
        catch (OperationCanceledException) when (token.IsCancellationRequested)
        {
            Volatile.Write(ref state, (int)LightProbeState.Stopped);
        }
        catch (Exception e)
        {
            Error = e;
            Volatile.Write(ref state, (int)LightProbeState.Faulted);
        }
    }

    /// <summary>Stops the worker (waits for the current measurement to finish) and disposes the source. The last snapshot stays.</summary>
    public void Stop()
    {
        lock (lifecycle)
        {
            if (worker is null) return;
            cts!.Cancel();
            worker.Join();
            source!.Dispose();
            cts.Dispose();
            (worker, source, cts) = (null, null, null);
            if (State != LightProbeState.Faulted) Volatile.Write(ref state, (int)LightProbeState.Stopped);
        }
    }

    /// <summary>Waits until a snapshot newer than <paramref name="afterSequence"/> is published, or the timeout passes.</summary>
    public ProbeSnapshot? WaitForNewer(long afterSequence, TimeSpan timeout)
    {
        var deadline = DateTime.UtcNow + timeout;
        while (DateTime.UtcNow < deadline)
        {
            var s = Latest;
            if (s is not null && s.Sequence > afterSequence) return s;
            if (State == LightProbeState.Faulted) return null;
            Thread.Sleep(5);
        }
        return null;
    }

    /// <summary>Stops the probe.</summary>
    public void Dispose() => Stop();
}

/// <summary>
/// Feeds a <see cref="LightProbe"/> from the synthetic studio: renders frames on the studio's orbit, unwraps
/// the mirror ball of each (<see cref="Unwrap"/>), projects SH9 over the confident texels and takes the
/// brightest texel as the light. A stand-in for the native probe pipeline (capture, HDR merge, light
/// extraction) that is built elsewhere.
/// </summary>
public sealed class StudioProbeSource : IProbeSource
{
    private readonly Studio studio;
    private readonly CameraModel camera;
    private readonly double exposureS;
    private readonly int envHeight;
    private readonly double fps;
    private int frame;

    /// <param name="hdriPath">The studio's HDRI.</param>
    /// <param name="exposureS">Exposure of every frame, seconds; 0 or less: the studio's choice (a white sheet on the table at 0.5 linear).</param>
    /// <param name="width">Frame width (height = 9/16 of it).</param>
    /// <param name="envHeight">Rows of the unwrapped map.</param>
    /// <param name="fps">Frame rate of the timestamps (frames are produced as fast as they can be).</param>
    public StudioProbeSource(string hdriPath, double exposureS, int width = 640, int envHeight = 64, double fps = 30)
    {
        camera = CameraModel.Create(CameraDescription.FromFov(width, width * 9 / 16, 60));
        try { studio = Studio.Create(new StudioOptions { HdriPath = hdriPath }, camera); }
        catch { camera.Dispose(); throw; }
        if (!(exposureS > 0))
        {
            using var truth = studio.TruthEnvironment(32);
            double[] sh = SphericalHarmonics.Project(truth);
            double Luma(int k) => 0.2126 * sh[3 * k] + 0.7152 * sh[3 * k + 1] + 0.0722 * sh[3 * k + 2];
            double tableE = Math.PI * 0.282095 * Luma(0) + 2 * Math.PI / 3 * 0.488603 * Luma(2) + Math.PI / 4 * 0.630784 * Luma(6);
            exposureS = 0.5 / (0.85 * Math.Max(tableE, 1e-9) / Math.PI * studio.Options.Gain);
        }
        (this.exposureS, this.envHeight, this.fps) = (exposureS, envHeight, fps);
    }

    /// <summary>Exposure of the frames, seconds (a renderer's film exposure is this times the gain).</summary>
    public double ExposureS => exposureS;

    /// <summary>The studio (for its truth).</summary>
    public Studio Studio => studio;

    /// <inheritdoc/>
    public ProbeSnapshot? Next(CancellationToken cancellationToken)
    {
        cancellationToken.ThrowIfCancellationRequested();
        var seq = new SequenceOptions();
        double a = (seq.OrbitStartDeg + seq.OrbitSweepDeg * ((frame * 0.05) % 1.0)) * Math.PI / 180;
        var rig = studio.Options.Rig;
        var mid = new Vec3(rig.SphereCenterM.X / 2, rig.SphereCenterM.Y / 2, 0);
        var eye = mid + new Vec3(seq.OrbitRadiusM * Math.Cos(a), seq.OrbitRadiusM * Math.Sin(a), seq.OrbitHeightM);
        var pose = Pose.LookAt(eye, mid, new Vec3(0, 0, 1));
        using var image = studio.Render(pose, exposureS, (ulong)frame);
        var options = new UnwrapOptions { EnvHeight = envHeight, ExposureS = exposureS, Gain = studio.Options.Gain, Response = studio.Options.Response };
        var (env, conf) = Unwrap.Run(image, camera, rig, pose, options);
        using (env)
        using (conf)
        {
            float[] map = env.ReadFloats(), confidence = conf.ReadFloats();
            float[] sh = SphericalHarmonics.ProjectFloat(env, conf);
            var light = Light.Brightest(map, env.Width, env.Height, 1.0);
            double t = frame++ / fps;
            // The arrays are fresh and never touched again: hand them over without another copy.
            return new ProbeSnapshot(0, t, map, env.Width, env.Height, confidence, sh, [light]);
        }
    }

    /// <summary>Frees the studio and camera.</summary>
    public void Dispose()
    {
        studio.Dispose();
        camera.Dispose();
    }
}
