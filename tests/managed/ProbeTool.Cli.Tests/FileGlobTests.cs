using ProbeTool.Cli.Commands;

namespace ProbeTool.Cli.Tests;

/// <summary>How the calibrate commands expand --images globs.</summary>
[TestFixture]
public class FileGlobTests
{
    private string _dir = "";

    [SetUp]
    public void MakeFiles()
    {
        _dir = Path.Combine(Path.GetTempPath(), "probetool-cli-tests", "globs");
        if (Directory.Exists(_dir)) Directory.Delete(_dir, true);
        Directory.CreateDirectory(_dir);
        foreach (string f in new[] { "left.jpg", "left01.jpg", "left02.jpg", "left1.jpg", "Left03.jpg", "left04.png" })
            File.WriteAllText(Path.Combine(_dir, f), "");
    }

    private List<string> Names(string glob) =>
        CalibrateCommand.ExpandFiles("--images", [Path.Combine(_dir, glob)]).Select(Path.GetFileName).ToList()!;

    [Test]
    public void QuestionMarkIsExactlyOneCharacter() =>
        // Directory.GetFiles would also give left.jpg and left1.jpg here.
        Assert.That(Names("left??.jpg"), Is.EqualTo(new[] { "left01.jpg", "left02.jpg" }));

    [Test]
    public void StarIsAnyRunAndCaseMatters() =>
        Assert.That(Names("left*.jpg"), Is.EqualTo(new[] { "left.jpg", "left01.jpg", "left02.jpg", "left1.jpg" }));

    [Test]
    public void NoMatchNamesTheOptionAndTheGlob()
    {
        var e = Assert.Throws<UserErrorException>(() => Names("right*.jpg"));
        Assert.That(e!.Message, Does.Contain("--images").And.Contain("right*.jpg").And.Contain("no file matches"));
    }
}
