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
        _dir = TestRunFolder.Path("globs");
        if (Directory.Exists(_dir)) Directory.Delete(_dir, true);
        Directory.CreateDirectory(_dir);
        foreach (string f in new[] { "left.jpg", "left01.jpg", "left02.jpg", "left1.jpg", "Left03.jpg", "left04.png", "leftx.jpg",
                                     "a1.png", "b2.png", "c3.png", ".hidden.jpg", "left-.jpg", "[x].jpg" })
            File.WriteAllText(Path.Combine(_dir, f), "");
        Directory.CreateDirectory(Path.Combine(_dir, "day1"));
        Directory.CreateDirectory(Path.Combine(_dir, "day2"));
        File.WriteAllText(Path.Combine(_dir, "day1", "shot.jpg"), "");
        File.WriteAllText(Path.Combine(_dir, "day2", "shot.jpg"), "");
    }

    private List<string> Names(string glob) =>
        CalibrateCommand.ExpandFiles("--images", [Path.Combine(_dir, glob)]).Select(Path.GetFileName).ToList()!;

    [Test]
    public void QuestionMarkIsExactlyOneCharacter() =>
        // Directory.GetFiles would also give left.jpg and left1.jpg here.
        Assert.That(Names("left??.jpg"), Is.EqualTo(new[] { "left01.jpg", "left02.jpg" }));

    [Test]
    public void StarIsAnyRunAndCaseMatters() =>
        Assert.That(Names("left*.jpg"), Is.EqualTo(new[] { "left-.jpg", "left.jpg", "left01.jpg", "left02.jpg", "left1.jpg", "leftx.jpg" }));

    [Test]
    public void ClassOfDigitsThenStar() =>
        // The form the issue reported as "no file matches".
        Assert.That(Names("left[0-9]*.jpg"), Is.EqualTo(new[] { "left01.jpg", "left02.jpg", "left1.jpg" }));

    [Test]
    public void ClassOfListedCharacters() =>
        Assert.That(Names("[ab]?.png"), Is.EqualTo(new[] { "a1.png", "b2.png" }));

    [Test]
    public void NegatedClassWithBangOrCaret()
    {
        Assert.That(Names("left[!0-9].jpg"), Is.EqualTo(new[] { "left-.jpg", "leftx.jpg" }));
        Assert.That(Names("left[^0-9x].jpg"), Is.EqualTo(new[] { "left-.jpg" }));
    }

    [Test]
    public void DashFirstOrLastInAClassIsLiteral() =>
        Assert.That(Names("left[-x].jpg"), Is.EqualTo(new[] { "left-.jpg", "leftx.jpg" }));

    [Test]
    public void BracesAreAlternatives()
    {
        Assert.That(Names("{a,b}*.png"), Is.EqualTo(new[] { "a1.png", "b2.png" }));
        Assert.That(Names("{a,c}?.png"), Is.EqualTo(new[] { "a1.png", "c3.png" }));
        // Nested, and a list of literal names.
        Assert.That(Names("{left0{1,2},a1}.*"), Is.EqualTo(new[] { "a1.png", "left01.jpg", "left02.jpg" }));
    }

    [Test]
    public void BraceAlternativesAreExpandedWithoutWildcards()
    {
        Assert.That(FileGlob.ExpandBraces("a{b,c{d,e}}f"), Is.EqualTo(new[] { "abf", "acdf", "acef" }));
        Assert.That(FileGlob.ExpandBraces("{single}"), Is.EqualTo(new[] { "{single}" }));
        Assert.That(FileGlob.ExpandBraces(@"\{a,b}"), Is.EqualTo(new[] { @"\{a,b}" }));
    }

    [Test]
    public void MissingLiteralAlternativeIsNamed()
    {
        var e = Assert.Throws<UserErrorException>(() => Names("{left01,left99}.jpg"));
        Assert.That(e!.Message, Does.Contain("left99.jpg").And.Contain("not found"));
    }

    [Test]
    public void StarDoesNotMatchHiddenFilesUnlessTheDotIsWritten()
    {
        Assert.That(Names("*.jpg"), Does.Not.Contain(".hidden.jpg"));
        Assert.That(Names(".h*.jpg"), Is.EqualTo(new[] { ".hidden.jpg" }));
    }

    [Test]
    public void EscapedBracketIsLiteral() =>
        Assert.That(Names(@"\[x\].jpg"), Is.EqualTo(new[] { "[x].jpg" }));

    [Test]
    public void GlobThatMatchesNothingNamesItselfAsBashDoes()
    {
        File.WriteAllText(Path.Combine(_dir, "shot[1].jpg"), "");  // no shot1.jpg: the class matches nothing
        Assert.That(Names("shot[1].jpg"), Is.EqualTo(new[] { "shot[1].jpg" }));
    }

    [Test]
    public void UnclosedBracketIsLiteral() =>
        Assert.That(FileGlob.MatchesName("left[.jpg", "left[.jpg"), Is.True);

    [Test]
    public void WildcardsInFolderParts() =>
        Assert.That(CalibrateCommand.ExpandFiles("--images", [Path.Combine(_dir, "day?", "*.jpg")]),
            Is.EqualTo(new[] { Path.Combine(_dir, "day1", "shot.jpg"), Path.Combine(_dir, "day2", "shot.jpg") }));

    [Test]
    public void OpenCvSampleChessboardsByClass()
    {
        // Debian's opencv-doc: left01..left14 without left10, beside left.jpg, which [0-9] excludes.
        const string data = "/usr/share/doc/opencv-doc/examples/data";
        var names = CalibrateCommand.ExpandFiles("--images", [Path.Combine(data, "left[0-9]*.jpg")]).Select(Path.GetFileName).ToList();
        Assert.That(names, Has.Count.EqualTo(13));
        Assert.That(names, Does.Not.Contain("left.jpg").And.Contain("left01.jpg").And.Contain("left14.jpg"));
        var lr = CalibrateCommand.ExpandFiles("--images", [Path.Combine(data, "{left,right}0[1-3].jpg")]).Select(Path.GetFileName);
        Assert.That(lr, Is.EqualTo(new[] { "left01.jpg", "left02.jpg", "left03.jpg", "right01.jpg", "right02.jpg", "right03.jpg" }));
    }

    [Test]
    public void NoMatchNamesTheOptionAndTheGlob()
    {
        var e = Assert.Throws<UserErrorException>(() => Names("right*.jpg"));
        Assert.That(e!.Message, Does.Contain("--images").And.Contain("right*.jpg").And.Contain("no file matches"));
    }
}
