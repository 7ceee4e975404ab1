namespace ProbeTool;

/// <summary>
/// All-or-nothing output files for the managed writers (charts, CSV, Markdown, JSON), the same convention as the
/// native writers (docs/formats.md#outputs-are-written-whole-or-not-at-all): the content goes to
/// <c>DIR/.NAME.tmp-PID-N.EXT</c> beside the file (the extension kept: encoders choose the format by it) and is renamed
/// over it when complete, so a run that fails, fills the disk or is killed leaves the previous file as it was.
/// </summary>
public static class AtomicFile
{
    private static long s_counter;

    /// <summary>
    /// Calls <paramref name="write"/> with a temporary path beside <paramref name="path"/>, then renames it over
    /// <paramref name="path"/>. If the folder is missing, the write throws or the rename fails, the temporary is
    /// removed, <paramref name="path"/> is untouched and an <see cref="IOException"/> naming <paramref name="path"/> is thrown.
    /// </summary>
    public static void Write(string path, Action<string> write)
    {
        string full = Path.GetFullPath(path);
        string folder = Path.GetDirectoryName(full)!;
        if (!Directory.Exists(folder))
            throw new IOException($"{path}: cannot write: the folder {folder} does not exist");
        string temporary = Path.Combine(folder,
            $".{Path.GetFileNameWithoutExtension(full)}.tmp-{Environment.ProcessId}-{Interlocked.Increment(ref s_counter)}{Path.GetExtension(full)}");
        try
        {
            write(temporary);
            File.Move(temporary, full, overwrite: true);
        }
        catch (Exception e) when (e is IOException or UnauthorizedAccessException)
        {
            TryDelete(temporary);
            // The message names the file the caller asked for, not the temporary.
            throw new IOException($"{path}: cannot write: {e.Message.Replace(temporary, path)}", e);
        }
        catch
        {
            TryDelete(temporary);
            throw;
        }
    }

    /// <summary><see cref="File.WriteAllText(string, string)"/>, whole or not at all.</summary>
    public static void WriteAllText(string path, string text) => Write(path, temporary => File.WriteAllText(temporary, text));

    /// <summary>A stream (JSON, CSV) written whole or not at all: <paramref name="write"/> fills it, then it is renamed over <paramref name="path"/>.</summary>
    public static void WriteStream(string path, Action<Stream> write) => Write(path, temporary =>
    {
        using var stream = File.Create(temporary);
        write(stream);
    });

    private static void TryDelete(string temporary)
    {
        try
        {
            File.Delete(temporary);
        }
        catch (IOException)
        {
            // Left behind at worst: a `.NAME.tmp-*` file is safe to delete (docs/formats.md).
        }
        catch (UnauthorizedAccessException)
        {
        }
    }
}
