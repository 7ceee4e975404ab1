using System.Text.Json;

namespace ProbeTool.Cli;

/// <summary>
/// A poses.json file: <c>{"poses":[{"file":"frame_00000.png","R_cm":[9 numbers, row-major],"t_cm_m":[3 numbers]}]}</c>,
/// T_cm mapping the marker frame to the camera frame (x_c = R x_m + t, metres).
/// </summary>
internal sealed record PoseEntry(int Index, string? File, Pose Pose);

internal static class PosesFile
{
    /// <summary>Reads every entry; any problem is a user error naming the file and the field ("poses[3].R_cm").</summary>
    public static IReadOnlyList<PoseEntry> Load(string option, string path)
    {
        using (JsonDocument doc = Inputs.Json(option, path))
        {
            string Where(string field) => $"{option} {path}: field {field}";
            if (doc.RootElement.ValueKind != JsonValueKind.Object || !doc.RootElement.TryGetProperty("poses", out var poses))
                throw new UserErrorException($"{Where("poses")}: missing (the file must be an object {{\"poses\": [...]}})");
            if (poses.ValueKind != JsonValueKind.Array)
                throw new UserErrorException($"{Where("poses")}: must be an array, is {poses.ValueKind}");
            var entries = new List<PoseEntry>();
            int i = 0;
            foreach (var item in poses.EnumerateArray())
            {
                string at = $"poses[{i}]";
                if (item.ValueKind != JsonValueKind.Object)
                    throw new UserErrorException($"{Where(at)}: must be an object, is {item.ValueKind}");
                string? file = null;
                if (item.TryGetProperty("file", out var f))
                {
                    if (f.ValueKind != JsonValueKind.String)
                        throw new UserErrorException($"{Where(at + ".file")}: must be a string, is {f.ValueKind}");
                    file = f.GetString();
                }
                double[] r = Numbers(item, "R_cm", 9, Where(at + ".R_cm"));
                double[] t = Numbers(item, "t_cm_m", 3, Where(at + ".t_cm_m"));
                entries.Add(new PoseEntry(i, file, new Pose(r, t)));
                i++;
            }
            return entries;
        }
    }

    private static double[] Numbers(JsonElement item, string name, int count, string where)
    {
        if (!item.TryGetProperty(name, out var a))
            throw new UserErrorException($"{where}: missing");
        if (a.ValueKind != JsonValueKind.Array)
            throw new UserErrorException($"{where}: must be an array of {count} numbers, is {a.ValueKind}");
        if (a.GetArrayLength() != count)
            throw new UserErrorException($"{where}: must hold {count} numbers, holds {a.GetArrayLength()}");
        var v = new double[count];
        int k = 0;
        foreach (var e in a.EnumerateArray())
        {
            if (e.ValueKind != JsonValueKind.Number || !e.TryGetDouble(out v[k]) || !double.IsFinite(v[k]))
                throw new UserErrorException($"{where}[{k}]: must be a finite number, is {e.GetRawText()}");
            k++;
        }
        return v;
    }
}
