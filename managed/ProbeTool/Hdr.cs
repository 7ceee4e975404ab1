using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>How <see cref="Hdr.CalibrateResponse"/> fits the response (<c>pt_hdr_calibrate_options</c>); unset properties take the plugin's defaults.</summary>
public sealed record ResponseCalibrationOptions
{
    /// <summary>Weight of the curve's second differences against the data; null: the plugin's.</summary>
    public double? Smoothness { get; init; }
    /// <summary>Code bins the sample pixels are spread over (4..256); null: the plugin's.</summary>
    public int? Bins { get; init; }
    /// <summary>Sample pixels per bin and per frame; null: the plugin's.</summary>
    public int? SamplesPerBin { get; init; }
    /// <summary>Seed of the sample selection; null: the plugin's.</summary>
    public ulong? Seed { get; init; }
}

/// <summary>What a calibration used and how well the curve fits (<c>pt_hdr_calibration_report</c>).</summary>
/// <param name="FrameCount">Frames of the bracket.</param>
/// <param name="Samples">Sample pixels used per channel R, G, B.</param>
/// <param name="RmsLogResidual">Weighted rms of ln f^-1(code) - ln(E t g), per channel.</param>
public sealed record ResponseCalibrationReport(int FrameCount, int[] Samples, double[] RmsLogResidual);

/// <summary>Where the response of a merge came from (<c>pt_hdr_response_source</c>).</summary>
public enum ResponseSource
{
    /// <summary>The response file given.</summary>
    File = 0,
    /// <summary>frames.json's "response".</summary>
    FramesJson = 1,
    /// <summary>Neither was there: the sRGB curve was assumed.</summary>
    AssumedSrgb = 2,
}

/// <summary>How <see cref="Hdr.Merge"/> weighs the samples (<c>pt_hdr_merge_options</c>); unset properties take the plugin's defaults.</summary>
public sealed record HdrMergeOptions
{
    /// <summary>Codes at or below are near-black and excluded; null: the plugin's (5).</summary>
    public int? LowCode { get; init; }
    /// <summary>Codes at or above are clipped and excluded; null: the plugin's (250).</summary>
    public int? HighCode { get; init; }
    /// <summary>Weight hat(code) x exposure x gain (true) or the hat alone; null: the plugin's (true).</summary>
    public bool? ExposureWeighting { get; init; }
    /// <summary>Threads (0: all cores); null: the plugin's (1).</summary>
    public int? Threads { get; init; }
}

/// <summary>What a merge did (<c>pt_hdr_merge_report</c>).</summary>
public sealed record HdrMergeReport(int FrameCount, ResponseSource ResponseSource, double MinExposureS, double MaxExposureS,
                                    long ClippedPixels, long UnmeasuredPixels, double MaxRadiance);

/// <summary>A light clipped even at the shortest exposure (<c>pt_hdr_clipped_light</c>).</summary>
/// <param name="Direction">Unit direction toward it, marker frame M.</param>
/// <param name="SolidAngleSr">Solid angle of its clipped texels.</param>
/// <param name="IrradianceLowerBound">RGB irradiance it gives a surface facing it, at least.</param>
/// <param name="IrradianceRecovered">RGB estimate from the sphere's shadow on the table, or null.</param>
/// <param name="WhyNotRecovered">Why there is no estimate ("" when there is).</param>
public sealed record ClippedLight(Vec3 Direction, double SolidAngleSr, Rgb IrradianceLowerBound, Rgb? IrradianceRecovered,
                                  string WhyNotRecovered);

/// <summary>What a direction-space merge did (<c>pt_hdr_direction_merge_report</c>).</summary>
public sealed record DirectionMergeReport(int FrameCount, ResponseSource ResponseSource, bool StaticCamera, double Coverage,
                                          long ClippedTexels, int ClippedLightCount, IReadOnlyList<ClippedLight> ClippedLights)
{
    /// <summary>The poses were tracked from the rig's tag (none were given).</summary>
    public bool PosesFromTag { get; init; }
    /// <summary>With <see cref="PosesFromTag"/>: frames whose own tag read (the others took a carried pose).</summary>
    public int TagTrackedFrames { get; init; }
}

/// <summary>
/// HDR from exposure brackets: the camera's response curve from a static bracket, and the
/// merge of a bracket into linear radiance (docs/formats.md#responsejson, #merged-exr). A folder
/// of frames holds frames.json (docs/formats.md#framesjson) and its 8-bit RGB frames.
/// </summary>
/// <remarks>Every method is thread-safe (no shared state).</remarks>
public static class Hdr
{
    /// <summary>
    /// Recovers the response per channel from the static bracket in <paramref name="framesDir"/>
    /// (Debevec and Malik) and writes <paramref name="responseOut"/> (response.json: 256 linear
    /// values per channel, code 255 = 1).
    /// </summary>
    /// <exception cref="ProbeToolIOException">The folder, frames.json or a frame cannot be read, or the output written.</exception>
    /// <exception cref="ProbeToolFormatException">A field of frames.json is wrong (the message names it).</exception>
    /// <exception cref="ProbeToolArgumentException">The bracket cannot calibrate (one frame, all clipped, ...).</exception>
    public static unsafe ResponseCalibrationReport CalibrateResponse(string framesDir, string responseOut,
                                                                     ResponseCalibrationOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(framesDir);
        ArgumentNullException.ThrowIfNull(responseOut);
        var o = new PtHdrCalibrateOptions();
        NativeMethods.pt_hdr_calibrate_options_defaults(&o);
        if (options is not null)
        {
            if (options.Smoothness is double s) o.smoothness = s;
            if (options.Bins is int b) o.bins = b;
            if (options.SamplesPerBin is int k) o.samples_per_bin = k;
            if (options.Seed is ulong seed) o.seed = seed;
        }
        var r = new PtHdrCalibrationReport { struct_size = (uint)sizeof(PtHdrCalibrationReport) };
        Status.Check(NativeMethods.pt_hdr_calibrate_response(framesDir, &o, responseOut, &r));
        return new ResponseCalibrationReport(r.frame_count, [r.samples[0], r.samples[1], r.samples[2]],
                                             [r.rms_log_residual[0], r.rms_log_residual[1], r.rms_log_residual[2]]);
    }

    /// <summary>Reads a response.json (or a parametric one) as linear values: [channel R/G/B][code 0..255].</summary>
    /// <exception cref="ProbeToolFormatException">A field is wrong (the message names the file and field).</exception>
    public static unsafe float[][] LoadResponse(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        var all = new float[768];
        fixed (float* p = all)
            Status.Check(NativeMethods.pt_hdr_response_load(path, p, (nuint)all.Length));
        return [all[..256], all[256..512], all[512..]];
    }

    /// <summary>
    /// Merges the static bracket in <paramref name="framesDir"/> into linear radiance and writes it
    /// as a float RGB EXR with the exposures and the response in its header. Without
    /// <paramref name="responsePath"/>: frames.json's response, else sRGB (the report says which).
    /// <paramref name="clippedOut"/>, when given, gets a 1-channel EXR of the clipped bits (1 R, 2 G, 4 B).
    /// </summary>
    public static unsafe HdrMergeReport Merge(string framesDir, string exrOut, string? responsePath = null,
                                              string? clippedOut = null, HdrMergeOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(framesDir);
        ArgumentNullException.ThrowIfNull(exrOut);
        var o = new PtHdrMergeOptions();
        NativeMethods.pt_hdr_merge_options_defaults(&o);
        if (options is not null)
        {
            if (options.LowCode is int lo) o.low_code = lo;
            if (options.HighCode is int hi) o.high_code = hi;
            if (options.ExposureWeighting is bool w) o.exposure_weighting = w ? 1 : 0;
            if (options.Threads is int t) o.threads = t;
        }
        var r = new PtHdrMergeReport { struct_size = (uint)sizeof(PtHdrMergeReport) };
        Status.Check(NativeMethods.pt_hdr_merge(framesDir, responsePath, &o, exrOut, clippedOut, &r));
        return new HdrMergeReport(r.frame_count, (ResponseSource)r.response_source, r.min_exposure_s, r.max_exposure_s,
                                  r.clipped_pixels, r.unmeasured_pixels, r.max_radiance);
    }

    /// <summary>
    /// Merges the bracket in <paramref name="framesDir"/> in the world map's direction space: each
    /// frame unwrapped at its own pose (<paramref name="poses"/>[i] for frames.json's frame i), so a
    /// moving camera does not ghost. Writes the map (and its confidence) as EXR and reports the
    /// lights that clipped at every exposure, with a lower bound and, for a static camera, the
    /// estimate from the sphere's shadow on the table. <paramref name="poses"/> null: each frame's pose from the
    /// rig's tag (the native tracker), carried to the frames where it does not read (a bracket's short exposures).
    /// </summary>
    public static unsafe DirectionMergeReport MergeDirections(string framesDir, CameraModel camera, Rig rig, IReadOnlyList<Pose>? poses,
                                                              string envOut, string? confidenceOut = null, string? responsePath = null,
                                                              int? envHeight = null)
    {
        ArgumentNullException.ThrowIfNull(framesDir);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        ArgumentNullException.ThrowIfNull(envOut);
        var o = new PtHdrDirectionMergeOptions();
        NativeMethods.pt_hdr_direction_merge_options_defaults(&o);
        if (envHeight is int h) o.env_height = h;
        var r = rig.ToNative();
        var p = new PtPose[poses?.Count ?? 0];
        for (int i = 0; i < p.Length; i++)
            p[i] = poses![i].ToNative();
        var report = new PtHdrDirectionMergeReport { struct_size = (uint)sizeof(PtHdrDirectionMergeReport) };
        fixed (PtPose* pp = p)
            Status.Check(NativeMethods.pt_hdr_merge_directions(framesDir, responsePath, camera.Handle, &r, poses is null ? null : pp,
                                                               (nuint)p.Length, &o, envOut, confidenceOut, &report));
        var lights = new List<ClippedLight>();
        for (int k = 0; k < Math.Min(report.clipped_light_count, PtHdrDirectionMergeReport.MaxClippedLights); k++)
        {
            ref var l = ref report.clipped_lights[k];
            Rgb? recovered = l.recovered != 0 ? new Rgb(l.irradiance_recovered[0], l.irradiance_recovered[1], l.irradiance_recovered[2]) : null;
            string why;
            fixed (byte* w = l.why_not_recovered)
                why = NativeMethods.ReadFixedString(w, PtHdrClippedLight.WhyCapacity);
            lights.Add(new ClippedLight(new Vec3(l.direction[0], l.direction[1], l.direction[2]), l.solid_angle_sr,
                                        new Rgb(l.irradiance_lower_bound[0], l.irradiance_lower_bound[1], l.irradiance_lower_bound[2]),
                                        recovered, why));
        }
        return new DirectionMergeReport(report.frame_count, (ResponseSource)report.response_source, report.static_camera != 0,
                                        report.coverage, report.clipped_texels, report.clipped_light_count, lights)
        {
            PosesFromTag = report.poses_from_tag != 0,
            TagTrackedFrames = report.tag_tracked_frames,
        };
    }
}
