namespace ProbeTool.Tests;

/// <summary><see cref="PointLight.Parse"/>: the native parser of a point light's text (pt_point_light_parse) from .NET.</summary>
[TestFixture]
public class PointLightParseTests
{
    [Test]
    public void FiveNumbersAreAGreyLampSevenAnRgbOne()
    {
        Assert.That(PointLight.Parse("0.24,-0.18,0.31,0.025,23", "lamp"),
                    Is.EqualTo(new PointLight(new Vec3(0.24, -0.18, 0.31), 0.025, Rgb.Gray(23))));
        Assert.That(PointLight.Parse("-0.2,0.1,0.4,0.02,5,4,3", "lamp"),
                    Is.EqualTo(new PointLight(new Vec3(-0.2, 0.1, 0.4), 0.02, new Rgb(5, 4, 3))));
    }

    [Test]
    public void BadTextIsAnArgumentErrorWhoseMessageStartsWithTheName()
    {
        var e = Assert.Throws<ProbeToolArgumentException>(() => PointLight.Parse("0.2,0.1,0.3,0.01,5,4", "--point-light"))!;
        Assert.That(e.Message, Does.StartWith("--point-light: \"0.2,0.1,0.3,0.01,5,4\" is not X,Y,Z,R,L").And.EndWith("(6 numbers)"));
        Assert.Throws<ArgumentNullException>(() => PointLight.Parse(null!, "lamp"));
    }
}
