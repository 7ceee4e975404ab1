using System.Globalization;

namespace ProbeTool.Cli;

/// <summary>Checks and reads user input, turning every failure into a <see cref="UserErrorException"/> that names the option and file.</summary>
internal static class Inputs
{
    /// <summary>The full path of an existing file, or a user error naming <paramref name="option"/>.</summary>
    public static string ExistingFile(string option, string path)
    {
        string full = Path.GetFullPath(path);
        if (Directory.Exists(full))
            throw new UserErrorException($"{option} {path}: is a directory, a file is needed");
        if (!File.Exists(full))
            throw new UserErrorException($"{option} {path}: file not found");
        return full;
    }

    /// <summary>Parses a JSON file (comments and trailing commas allowed), or a user error naming the option, file and line.</summary>
    public static System.Text.Json.JsonDocument Json(string option, string path)
    {
        string full = ExistingFile(option, path);
        try
        {
            return System.Text.Json.JsonDocument.Parse(File.ReadAllBytes(full), new System.Text.Json.JsonDocumentOptions
            {
                AllowTrailingCommas = true, CommentHandling = System.Text.Json.JsonCommentHandling.Skip,
            });
        }
        catch (System.Text.Json.JsonException e)
        {
            throw new UserErrorException($"{option} {path}: not valid JSON (line {e.LineNumber + 1}, byte {e.BytePositionInLine + 1}): {e.Message}", e);
        }
        catch (IOException e)
        {
            throw new UserErrorException($"{option} {path}: cannot be read: {e.Message}", e);
        }
    }

    /// <summary>The full path of an existing folder holding frames.json, or a user error naming <paramref name="option"/>.</summary>
    public static string ExistingFolderWithFramesJson(string option, string path)
    {
        string full = Path.GetFullPath(path);
        if (File.Exists(full))
            throw new UserErrorException($"{option} {path}: is a file, a folder with frames.json is needed");
        if (!Directory.Exists(full))
            throw new UserErrorException($"{option} {path}: folder not found");
        if (!File.Exists(Path.Combine(full, "frames.json")))
            throw new UserErrorException($"{option} {path}: has no frames.json (docs/formats.md#framesjson)");
        return full;
    }

    /// <summary>Runs a loader; a native user-level error becomes a user error naming the option and file.</summary>
    public static T Load<T>(string option, string path, Func<string, T> load)
    {
        string full = ExistingFile(option, path);
        try
        {
            return load(full);
        }
        catch (ProbeToolException e) when (e is not ProbeToolInternalException)
        {
            // The native message usually names the file already: do not say it twice.
            bool named = e.Message.Contains(full, StringComparison.Ordinal) || e.Message.Contains(path, StringComparison.Ordinal);
            throw new UserErrorException(named ? $"{option}: {e.Message}" : $"{option} {path}: {e.Message}", e);
        }
    }

    /// <summary>Runs a native call whose failure is the user's (an option value out of range), naming the option.</summary>
    public static T Native<T>(string what, Func<T> call)
    {
        try
        {
            return call();
        }
        catch (ProbeToolException e) when (e is ProbeToolArgumentException or ProbeToolFormatException or ProbeToolIOException)
        {
            throw new UserErrorException($"{what}: {e.Message}", e);
        }
    }

    /// <summary>"1,2.5,3e-3" as numbers (invariant culture), or a user error naming the option.</summary>
    public static double[] NumberList(string option, string text)
    {
        var parts = text.Split(',', StringSplitOptions.TrimEntries);
        var values = new double[parts.Length];
        for (int i = 0; i < parts.Length; i++)
        {
            if (!double.TryParse(parts[i], NumberStyles.Float, CultureInfo.InvariantCulture, out values[i]) ||
                !double.IsFinite(values[i]))
                throw new UserErrorException($"{option} \"{text}\": item {i + 1} (\"{parts[i]}\") is not a number");
        }
        return values;
    }

    /// <summary>
    /// Exposure times "T1,T2,..." (seconds) as numbers, each > 0, at most <paramref name="max"/>
    /// of them, or a user error naming the option (probe's --exposure-cycle, ball's --exposure-s).
    /// </summary>
    public static double[] Exposures(string option, string text, int max = 64)
    {
        var values = NumberList(option, text);
        Require(values.All(e => e > 0), $"{option} {text}: every exposure must be > 0 seconds");
        Require(values.Length <= max, $"{option}: at most {max} exposures");
        return values;
    }

    /// <summary>"A,B,C" with exactly <paramref name="count"/> numbers named by <paramref name="shape"/> ("CX,CY,R").</summary>
    public static double[] Tuple(string option, string text, int count, string shape)
    {
        var values = NumberList(option, text);
        Require(values.Length == count, $"{option} \"{text}\": needs {shape}");
        return values;
    }

    /// <summary>
    /// A --response argument: a response.json that must exist or, where <paramref name="keywords"/>
    /// are accepted (ball: srgb, linear, gamma:G, recover), one of them as given.
    /// </summary>
    public static string ResponseArgument(string option, string value, bool keywords)
    {
        bool keyword = value.ToLowerInvariant() is "srgb" or "linear" or "recover" ||
                       value.StartsWith("gamma:", StringComparison.OrdinalIgnoreCase);
        return keywords && keyword ? value : ExistingFile(option, value);
    }

    /// <summary>A unit direction for a summary line: "(x, y, z)" to 3 decimals.</summary>
    public static string Direction(Vec3 d) => $"({F(d.X, "0.000")}, {F(d.Y, "0.000")}, {F(d.Z, "0.000")})";

    /// <summary>The option's value when the user gave it, null when it was left out.</summary>
    public static T? Given<T>(System.CommandLine.ParseResult parse, System.CommandLine.Option<T> option) where T : struct =>
        parse.GetResult(option) is { Implicit: false } ? parse.GetValue(option) : null;

    /// <summary>A user error unless <paramref name="ok"/>.</summary>
    public static void Require(bool ok, string message)
    {
        if (!ok)
            throw new UserErrorException(message);
    }

    /// <summary>Formats a number for output (invariant culture).</summary>
    public static string F(double v, string format = "G6") => v.ToString(format, CultureInfo.InvariantCulture);
}
