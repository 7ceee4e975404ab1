using System.Text.Json;

namespace ProbeTool.Cli;

/// <summary>One entry of a frames.json file (docs/formats.md).</summary>
internal sealed record FrameEntry(int Index, string File, double ExposureS, double Gain, double TimestampS);

/// <summary>
/// A frames.json file: <c>{"frames":[{"file","exposure_s"?,"timestamp_s","gain"?}], "response"?}</c>.
/// Paths in "file" are relative to the file's folder; exposure_s and gain left out come from the frame's EXIF.
/// </summary>
internal static class FramesFile
{
    /// <summary>Reads every entry; any problem is a user error naming the file and the field ("frames[2].exposure_s").</summary>
    public static IReadOnlyList<FrameEntry> Load(string option, string path)
    {
        using (JsonDocument doc = Inputs.Json(option, path))
        {
            string Where(string field) => $"{option} {path}: field {field}";
            if (doc.RootElement.ValueKind != JsonValueKind.Object || !doc.RootElement.TryGetProperty("frames", out var frames)
                || frames.ValueKind != JsonValueKind.Array)
                throw new UserErrorException($"{Where("frames")}: missing or not an array (the file must be {{\"frames\": [...]}})");
            var entries = new List<FrameEntry>();
            int i = 0;
            foreach (var item in frames.EnumerateArray())
            {
                string at = $"frames[{i}]";
                if (item.ValueKind != JsonValueKind.Object)
                    throw new UserErrorException($"{Where(at)}: must be an object");
                string file = item.TryGetProperty("file", out var f) && f.ValueKind == JsonValueKind.String && f.GetString() is { Length: > 0 } s
                    ? s : throw new UserErrorException($"{Where(at + ".file")}: missing or not a non-empty string");
                double Number(string name, double? fallback, Func<double, bool> valid, string rule)
                {
                    if (!item.TryGetProperty(name, out var v))
                        return fallback ?? throw new UserErrorException($"{Where($"{at}.{name}")}: missing");
                    if (v.ValueKind != JsonValueKind.Number || !valid(v.GetDouble()))
                        throw new UserErrorException($"{Where($"{at}.{name}")}: must be a number {rule}, is {v}");
                    return v.GetDouble();
                }
                // What frames.json leaves out comes from the frame's EXIF (docs/formats.md#framesjson).
                PhotoMetadata? exif = null;
                PhotoMetadata Exif() => exif ??= Inputs.Load(option, Path.Combine(Path.GetDirectoryName(Path.GetFullPath(path))!, file),
                    p => Photo.ReadInfo(p)).Metadata;
                double exposure = item.TryGetProperty("exposure_s", out _)
                    ? Number("exposure_s", null, x => x > 0 && double.IsFinite(x), "> 0 (seconds)")
                    : Exif().ExposureS ?? throw new UserErrorException($"{Where($"{at}.exposure_s")}: missing, and {file} has no EXIF ExposureTime");
                double gain = item.TryGetProperty("gain", out _) ? Number("gain", 1.0, x => x > 0 && double.IsFinite(x), "> 0") : Exif().Gain ?? 1.0;
                entries.Add(new FrameEntry(i, file, exposure, gain, Number("timestamp_s", 0.0, double.IsFinite, "(seconds)")));
                i++;
            }
            if (entries.Count == 0)
                throw new UserErrorException($"{Where("frames")}: is empty");
            return entries;
        }
    }
}
