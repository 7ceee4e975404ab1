using System.Numerics;

namespace ProbeTool.Rendering.Tests;

public class ObjLoaderTests
{
    private string dir = null!;

    [SetUp]
    public void MakeDir() => dir = Directory.CreateTempSubdirectory("probetool-obj-").FullName;

    [TearDown]
    public void RemoveDir() => Directory.Delete(dir, recursive: true);

    private string Write(string name, string text)
    {
        string path = Path.Combine(dir, name);
        File.WriteAllText(path, text);
        return path;
    }

    [Test]
    public void ParsesQuadWithUvsAndNormals()
    {
        string path = Write("quad.obj", """
            # a unit quad in the xy plane
            o quad
            v 0 0 0
            v 1 0 0
            v 1 1 0
            v 0 1 0
            vt 0 0
            vt 1 0
            vt 1 1
            vt 0 1
            vn 0 0 2
            f 1/1/1 2/2/1 3/3/1 4/4/1
            """);
        Mesh m = Mesh.LoadObj(path);
        Assert.That(m.Indices, Has.Count.EqualTo(6), "quad -> two triangles");
        Assert.That(m.Positions, Has.Count.EqualTo(4));
        Assert.That(m.Normals, Is.All.EqualTo(Vector3.UnitZ), "normals are normalised");
        Assert.That(m.Uvs[2], Is.EqualTo(new Vector2(1, 1)));
        Assert.That(m.Positions[m.Indices[4]], Is.EqualTo(new Vector3(1, 1, 0)));
    }

    [Test]
    public void ComputesNormalsWhenMissingAndAcceptsNegativeIndices()
    {
        // Tetrahedron corner: three faces meeting at the origin; winding gives outward normals.
        string path = Write("tri.obj", """
            v 1 0 0
            v 0 1 0
            v 0 0 1
            f -3 -2 -1
            f 1//  2 3
            """);
        Mesh m = Mesh.LoadObj(path);
        Assert.That(m.Indices, Has.Count.EqualTo(6));
        var expected = Vector3.Normalize(Vector3.One);
        foreach (Vector3 n in m.Normals)
            Assert.That(Vector3.Distance(n, expected), Is.LessThan(1e-6f));
    }

    [TestCase("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range")]
    [TestCase("v 0 0 0\nv 1 zero 0\n", 2, "not a number")]
    [TestCase("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "at least 3")]
    [TestCase("v 0 0 0\nv 1 0 0\nv 0 1 0\n\n# ok\nf 1/x 2 3\n", 6, "bad texture index")]
    public void RejectsMalformedInputNamingFileAndLine(string text, int line, string reason)
    {
        string path = Write("bad.obj", text);
        var ex = Assert.Throws<InvalidDataException>(() => Mesh.LoadObj(path));
        Assert.That(ex!.Message, Does.StartWith($"{path}:{line}:"));
        Assert.That(ex.Message, Does.Contain(reason));
    }

    [Test]
    public void GeneratedMeshesHaveUnitNormalsAndOutwardWinding()
    {
        foreach (Mesh m in new[] { Mesh.Sphere(0.5f, 16, 8), Mesh.Torus(1f, 0.25f, 24, 12) })
        {
            Assert.That(m.Normals.All(n => MathF.Abs(n.Length() - 1) < 1e-5f));
            for (int t = 0; t < m.Indices.Count; t += 3)
            {
                Vector3 a = m.Positions[m.Indices[t]], b = m.Positions[m.Indices[t + 1]], c = m.Positions[m.Indices[t + 2]];
                Vector3 face = Vector3.Cross(b - a, c - a);
                Vector3 n = m.Normals[m.Indices[t]] + m.Normals[m.Indices[t + 1]] + m.Normals[m.Indices[t + 2]];
                Assert.That(Vector3.Dot(face, n), Is.GreaterThan(0), $"triangle {t / 3} winds inward");
            }
        }
    }
}
