namespace ProbeTool.Tests;

/// <summary><see cref="AtomicFile"/>: the managed writers' output is whole or absent, the previous file kept on failure.</summary>
public class AtomicFileTests
{
    [Test]
    public void AWriteReplacesTheFileThroughATemporaryBesideIt()
    {
        using var dir = new TestSupport.TempDir();
        string path = dir.File("chart.png");
        File.WriteAllText(path, "old");
        string? seen = null;
        AtomicFile.Write(path, temporary =>
        {
            seen = temporary;
            File.WriteAllText(temporary, "new");
            Assert.That(File.ReadAllText(path), Is.EqualTo("old"), "the file is untouched until the rename");
        });
        Assert.That(File.ReadAllText(path), Is.EqualTo("new"));
        Assert.That(Path.GetDirectoryName(seen), Is.EqualTo(dir.Path), "same folder: the rename is atomic");
        Assert.That(Path.GetFileName(seen), Does.StartWith(".chart.tmp-").And.EndWith(".png"), "the extension is kept for encoders");
        Assert.That(Directory.GetFiles(dir.Path), Is.EqualTo(new[] { path }));
    }

    [Test]
    public void AFailedWriteLeavesThePreviousFileAndNoTemporary()
    {
        using var dir = new TestSupport.TempDir();
        string path = dir.File("summary.md");
        File.WriteAllText(path, "previous");
        var e = Assert.Throws<IOException>(() => AtomicFile.Write(path, temporary =>
        {
            File.WriteAllText(temporary, "half");
            throw new IOException($"{temporary}: No space left on device");
        }));
        Assert.That(e!.Message, Does.Contain(path).And.Not.Contain(".tmp-"), "the message names the file, not the temporary");
        Assert.That(File.ReadAllText(path), Is.EqualTo("previous"));
        Assert.That(Directory.GetFiles(dir.Path), Is.EqualTo(new[] { path }));
        // Not an I/O failure: the writer's own exception goes through unchanged, the temporary removed all the same.
        Assert.Throws<InvalidOperationException>(() => AtomicFile.Write(path, temporary =>
        {
            File.WriteAllText(temporary, "half");
            throw new InvalidOperationException("the encoder failed");
        }));
        Assert.Throws<FormatException>(() => AtomicFile.WriteStream(path, s => { s.WriteByte(1); throw new FormatException("bad"); }));
        Assert.That(Directory.GetFiles(dir.Path), Is.EqualTo(new[] { path }));
        Assert.That(File.ReadAllText(path), Is.EqualTo("previous"));
    }

    [Test]
    public void AMissingFolderIsAnIOExceptionNamingTheFile()
    {
        using var dir = new TestSupport.TempDir();
        string path = Path.Combine(dir.Path, "no", "such", "soak.png");
        var e = Assert.Throws<IOException>(() => AtomicFile.WriteAllText(path, "x"));
        Assert.That(e!.Message, Does.Contain(path));
    }
}
