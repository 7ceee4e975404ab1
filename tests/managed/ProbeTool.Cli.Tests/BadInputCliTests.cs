namespace ProbeTool.Cli.Tests;

/// <summary>
/// Broken input files through the CLI (docs/reliability.md#bad-input): `probetool probe` exits 2 with one
/// "error: ..." line naming the option and the file, whichever of its inputs is broken; the others are valid.
/// </summary>
[NonParallelizable]
public class BadInputCliTests
{
    private string _root = null!, _camera = null!, _rig = null!, _emptyFolder = null!;

    [OneTimeSetUp]
    public void SetUp()
    {
        _root = TestRunFolder.Path("bad-input");
        if (Directory.Exists(_root)) Directory.Delete(_root, true);
        Directory.CreateDirectory(_root);
        _camera = Path.Combine(_root, "camera.cameramodel");
        using (var camera = CameraModel.Create(CameraDescription.FromFov(320, 240, 60)))
            camera.Save(_camera);
        _rig = Path.Combine(_root, "rig.json");
        Rig.Defaults().Save(_rig);
        _emptyFolder = Path.Combine(_root, "no-frames");
        Directory.CreateDirectory(_emptyFolder);
    }

    [OneTimeTearDown]
    public void TearDown() => Directory.Delete(_root, true);

    private string Write(string name, string text)
    {
        string path = Path.Combine(_root, name);
        File.WriteAllText(path, text);
        return path;
    }

    // Runs `probetool probe` and returns its exit code and what it printed on stderr.
    private (int code, string error) Probe(string input, string camera, string rig)
    {
        var r = CliRun.Invoke(new Commands.ProbeCommand(), "--input", input, "--camera", camera, "--rig", rig, "--out", Path.Combine(_root, "out"));
        return (r.Code, r.Stderr);
    }

    [Test]
    public void ACameraModelCutMidListIsExitCode2NamingTheFile()
    {
        string text = File.ReadAllText(_camera);
        string cut = Write("cut.cameramodel", text[..(text.IndexOf('[') + 4)]);
        var (code, error) = Probe(_emptyFolder, cut, _rig);
        Assert.That(code, Is.EqualTo(2), error);
        Assert.That(error, Does.StartWith("error: --camera").And.Contain(cut));
    }

    [Test]
    public void ARigWithAWrongTypeIsExitCode2NamingTheFileAndTheField()
    {
        string valid = File.ReadAllText(_rig);
        string wrong = System.Text.RegularExpressions.Regex.Replace(valid, "\"id\":\\s*0", "\"id\": \"zero\"");
        Assert.That(wrong, Is.Not.EqualTo(valid), "the default rig.json names its marker id 0");
        string rig = Write("rig-wrong-type.json", wrong);
        var (code, error) = Probe(_emptyFolder, _camera, rig);
        Assert.That(code, Is.EqualTo(2), error);
        Assert.That(error, Does.StartWith("error: --rig").And.Contain(rig).And.Contain("marker.id"));
    }

    [Test]
    public void AnEmptyRigFileIsExitCode2NamingTheFile()
    {
        string rig = Write("empty-rig.json", "");
        var (code, error) = Probe(_emptyFolder, _camera, rig);
        Assert.That(code, Is.EqualTo(2), error);
        Assert.That(error, Does.StartWith("error: --rig").And.Contain(rig));
    }

    [Test]
    public void AMissingCameraFileIsExitCode2NamingTheFile()
    {
        string missing = Path.Combine(_root, "missing.cameramodel");
        var (code, error) = Probe(_emptyFolder, missing, _rig);
        Assert.That(code, Is.EqualTo(2), error);
        Assert.That(error, Does.StartWith("error: --camera").And.Contain("missing.cameramodel"));
    }

    [Test]
    public void AFolderWithoutFramesJsonIsExitCode2NamingIt()
    {
        var (code, error) = Probe(_emptyFolder, _camera, _rig);
        Assert.That(code, Is.EqualTo(2), error);
        Assert.That(error, Does.StartWith("error: ").And.Contain("frames.json"));
    }
}
