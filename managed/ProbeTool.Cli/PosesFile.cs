namespace ProbeTool.Cli;

/// <summary>
/// A poses.json file (docs/formats.md#truth), read by the native side (<see cref="EnvironmentMaps.LoadPoses"/>);
/// here only its errors become user errors naming the option.
/// </summary>
internal static class PosesFile
{
    /// <summary>Reads every entry; any problem is a user error naming the option, the file and the field ("poses[3].R_cm").</summary>
    public static IReadOnlyList<PoseEntry> Load(string option, string path) => Inputs.Load(option, path, EnvironmentMaps.LoadPoses);
}
