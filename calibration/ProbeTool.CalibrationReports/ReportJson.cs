using System.Text.Json;

namespace ProbeTool.CalibrationReports;

/// <summary>A report or bench file that cannot be read: the message names the file and the field or line.</summary>
public sealed class CalibrationReportException(string message, Exception? inner = null) : IOException(message, inner);

/// <summary>
/// Reads fields of a report.json, every failure a <see cref="CalibrationReportException"/> naming the
/// file and the field's path ("views[2].rms_px").
/// </summary>
internal sealed class ReportJson
{
    public string File { get; }
    public JsonElement Root { get; }

    private ReportJson(string file, JsonElement root) => (File, Root) = (file, root);

    public static ReportJson Load(string file)
    {
        using var doc = ParseJson(file);
        if (doc.RootElement.ValueKind != JsonValueKind.Object)
            throw new CalibrationReportException($"{file}: not a JSON object");
        return new ReportJson(file, doc.RootElement.Clone());
    }

    /// <summary>The full path of an existing file, or an error naming it.</summary>
    public static string ExistingFile(string path)
    {
        string full = Path.GetFullPath(path);
        if (!System.IO.File.Exists(full))
            throw new CalibrationReportException($"{path}: file not found");
        return full;
    }

    private static JsonDocument ParseJson(string path)
    {
        string full = ExistingFile(path);
        try
        {
            return JsonDocument.Parse(System.IO.File.ReadAllBytes(full));
        }
        catch (JsonException e)
        {
            throw new CalibrationReportException($"{path}: not valid JSON (line {e.LineNumber + 1}, byte {e.BytePositionInLine + 1}): {e.Message}", e);
        }
    }

    public CalibrationReportException Error(string field, string what) => new($"{File}: {field}: {what}");

    /// <summary>The member <paramref name="name"/> of the object at <paramref name="path"/>, or null when absent.</summary>
    public JsonElement? Optional(JsonElement obj, string path, string name) =>
        obj.TryGetProperty(name, out var v) && v.ValueKind != JsonValueKind.Null ? v : null;

    public JsonElement Get(JsonElement obj, string path, string name) =>
        Optional(obj, path, name) ?? throw Error(Join(path, name), "missing");

    public double Number(JsonElement obj, string path, string name) => Number(Get(obj, path, name), Join(path, name));

    public double Number(JsonElement v, string field)
    {
        if (v.ValueKind != JsonValueKind.Number || !v.TryGetDouble(out double d) || !double.IsFinite(d))
            throw Error(field, $"not a number ({Show(v)})");
        return d;
    }

    public int Int(JsonElement obj, string path, string name)
    {
        var v = Get(obj, path, name);
        if (v.ValueKind != JsonValueKind.Number || !v.TryGetInt32(out int i))
            throw Error(Join(path, name), $"not an integer ({Show(v)})");
        return i;
    }

    public string String(JsonElement obj, string path, string name)
    {
        var v = Get(obj, path, name);
        return v.ValueKind == JsonValueKind.String ? v.GetString()! : throw Error(Join(path, name), $"not a string ({Show(v)})");
    }

    public bool Bool(JsonElement obj, string path, string name, bool absent)
    {
        if (Optional(obj, path, name) is not JsonElement v) return absent;
        return v.ValueKind switch
        {
            JsonValueKind.True => true,
            JsonValueKind.False => false,
            _ => throw Error(Join(path, name), $"not true or false ({Show(v)})"),
        };
    }

    public List<JsonElement> Array(JsonElement obj, string path, string name) => Array(Get(obj, path, name), Join(path, name));

    public List<JsonElement> Array(JsonElement v, string field) =>
        v.ValueKind == JsonValueKind.Array ? v.EnumerateArray().ToList() : throw Error(field, $"not an array ({Show(v)})");

    /// <summary>An array of exactly <paramref name="count"/> numbers (any count when negative).</summary>
    public double[] Numbers(JsonElement v, string field, int count = -1)
    {
        var items = Array(v, field);
        if (count >= 0 && items.Count != count)
            throw Error(field, $"{items.Count} numbers, {count} expected");
        return items.Select((e, i) => Number(e, $"{field}[{i}]")).ToArray();
    }

    public double[] Numbers(JsonElement obj, string path, string name, int count = -1) =>
        Numbers(Get(obj, path, name), Join(path, name), count);

    public static string Join(string path, string name) => path.Length == 0 ? name : $"{path}.{name}";

    private static string Show(JsonElement v)
    {
        string text = v.GetRawText();
        return text.Length <= 40 ? text : text[..37] + "...";
    }
}
