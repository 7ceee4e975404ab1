using System.Globalization;
using System.Numerics;
using System.Text;

namespace ProbeTool.Rendering.Scenes;

/// <summary>Generators of the sample scenes' models (z up, metres, base on z = 0) and an OBJ writer.</summary>
public static class Models
{
    /// <summary>
    /// A closed cylinder (a drinks can) of <paramref name="radius"/> and <paramref name="height"/>, base on z = 0.
    /// The side's u runs once around from +x toward +y, v from the bottom (0) to the top (1), so a decal wraps
    /// the side; the caps take the side's edge rows (v = 0 bottom, v = 1 top), so a label band leaves them bare.
    /// </summary>
    public static Mesh Can(float radius = 0.033f, float height = 0.12f, int segments = 96)
    {
        var pos = new List<Vector3>(); var nrm = new List<Vector3>(); var uv = new List<Vector2>(); var idx = new List<int>();
        for (int j = 0; j <= segments; j++)
        {
            double a = 2 * Math.PI * j / segments;
            var n = new Vector3((float)Math.Cos(a), (float)Math.Sin(a), 0);
            for (int k = 0; k <= 1; k++)
            {
                pos.Add(n * radius + new Vector3(0, 0, k * height));
                nrm.Add(n);
                uv.Add(new Vector2((float)j / segments, k));
            }
        }
        for (int j = 0; j < segments; j++)
        {
            int a = 2 * j, b = a + 2; // a: bottom at j, a+1: top at j
            idx.AddRange([a, b, a + 1, a + 1, b, b + 1]);
        }
        foreach (var (z, up) in new[] { (0f, -1f), (height, 1f) })
        {
            int centre = pos.Count;
            float capV = up > 0 ? 1f : 0f;
            pos.Add(new Vector3(0, 0, z)); nrm.Add(new Vector3(0, 0, up)); uv.Add(new Vector2(0.5f, capV));
            for (int j = 0; j <= segments; j++)
            {
                double a = 2 * Math.PI * j / segments;
                float c = (float)Math.Cos(a), s = (float)Math.Sin(a);
                pos.Add(new Vector3(c * radius, s * radius, z)); nrm.Add(new Vector3(0, 0, up)); uv.Add(new Vector2((float)j / segments, capV));
            }
            for (int j = 0; j < segments; j++)
                if (up > 0) idx.AddRange([centre, centre + 1 + j, centre + 2 + j]);
                else idx.AddRange([centre, centre + 2 + j, centre + 1 + j]);
        }
        return new Mesh(pos.ToArray(), nrm.ToArray(), uv.ToArray(), idx.ToArray());
    }

    /// <summary>A globe: a UV sphere of <paramref name="radius"/> resting on z = 0 (centre at z = radius).</summary>
    public static Mesh Globe(float radius = 0.06f, int segments = 96, int rings = 48)
    {
        var s = Mesh.Sphere(radius, segments, rings);
        return new Mesh(s.Positions.Select(p => p + new Vector3(0, 0, radius)).ToArray(), s.Normals.ToArray(), s.Uvs.ToArray(), s.Indices.ToArray());
    }

    /// <summary>
    /// Reads Bezier patches in the classic text layout (patch count; per patch 16 one-based indices, row-major
    /// 4x4; point count; one "x y z" per point; '#' comments, commas or spaces between numbers).
    /// </summary>
    /// <exception cref="InvalidDataException">Malformed file; the message names the file and what is wrong.</exception>
    public static (Vector3[] Points, int[][] Patches) LoadBezierPatches(string path) => ParseBezierPatches(File.ReadLines(path), path);

    /// <summary>The Utah teapot's patches as embedded in this library (a copy of samples/models/teapot.bpt).</summary>
    public static (Vector3[] Points, int[][] Patches) EmbeddedTeapotPatches()
    {
        using var stream = typeof(Models).Assembly.GetManifestResourceStream("ProbeTool.Rendering.teapot.bpt")
            ?? throw new InvalidOperationException("teapot.bpt is not embedded in ProbeTool.Rendering");
        using var reader = new StreamReader(stream);
        var lines = new List<string>();
        while (reader.ReadLine() is { } line) lines.Add(line);
        return ParseBezierPatches(lines, "teapot.bpt (embedded)");
    }

    private static (Vector3[] Points, int[][] Patches) ParseBezierPatches(IEnumerable<string> lines, string path)
    {
        var numbers = new List<string>();
        foreach (string raw in lines)
        {
            string line = raw;
            int hash = line.IndexOf('#');
            if (hash >= 0) line = line[..hash];
            numbers.AddRange(line.Split([' ', '\t', ','], StringSplitOptions.RemoveEmptyEntries));
        }
        int at = 0;
        string Next(string what) => at < numbers.Count ? numbers[at++] : throw new InvalidDataException($"{path}: ends before {what}");
        int Int(string what) => int.TryParse(Next(what), NumberStyles.Integer, CultureInfo.InvariantCulture, out int v) ? v : throw new InvalidDataException($"{path}: {what} is not an integer");
        int patchCount = Int("the patch count");
        if (patchCount < 1 || patchCount > 100000) throw new InvalidDataException($"{path}: patch count {patchCount} out of range");
        var patches = new int[patchCount][];
        for (int p = 0; p < patchCount; p++)
        {
            patches[p] = new int[16];
            for (int k = 0; k < 16; k++) patches[p][k] = Int($"index {k} of patch {p}") - 1;
        }
        int pointCount = Int("the point count");
        var points = new Vector3[pointCount];
        for (int i = 0; i < pointCount; i++)
        {
            float F(string what) => float.TryParse(Next(what), NumberStyles.Float, CultureInfo.InvariantCulture, out float v) && float.IsFinite(v) ? v : throw new InvalidDataException($"{path}: {what} is not a number");
            points[i] = new Vector3(F($"x of point {i}"), F($"y of point {i}"), F($"z of point {i}"));
        }
        foreach (var (patch, p) in patches.Select((q, i) => (q, i)))
            foreach (int k in patch)
                if ((uint)k >= (uint)pointCount) throw new InvalidDataException($"{path}: patch {p} uses point {k + 1}, have {pointCount}");
        return (points, patches);
    }

    /// <summary>
    /// Tessellates bicubic Bezier patches into an n x n grid of quads each, scaled by <paramref name="scale"/>.
    /// Normals are the cross product of the partial derivatives; where a patch edge collapses to a point
    /// (the teapot's lid and bottom centres), the derivative is taken a little inside the patch.
    /// </summary>
    public static Mesh Tessellate(Vector3[] points, int[][] patches, int n = 12, float scale = 1f)
    {
        var pos = new List<Vector3>(); var nrm = new List<Vector3>(); var uv = new List<Vector2>(); var idx = new List<int>();
        foreach (var patch in patches)
        {
            var cp = patch.Select(i => points[i] * scale).ToArray();
            int base0 = pos.Count;
            for (int i = 0; i <= n; i++)
                for (int j = 0; j <= n; j++)
                {
                    float u = (float)i / n, v = (float)j / n;
                    pos.Add(Eval(cp, u, v));
                    Vector3 normal = NormalAt(cp, u, v);
                    nrm.Add(normal);
                    uv.Add(new Vector2(v, u));
                }
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++)
                {
                    int a = base0 + i * (n + 1) + j, b = a + n + 1;
                    idx.AddRange([a, b, a + 1, a + 1, b, b + 1]);
                }
        }
        return new Mesh(pos.ToArray(), nrm.ToArray(), uv.ToArray(), idx.ToArray());
    }

    /// <summary>The Utah teapot from its patch file (null: the embedded copy), scaled so that the rim radius 1.5 becomes <paramref name="scale"/> x 1.5 m.</summary>
    public static Mesh Teapot(string? bptPath = null, float scale = 0.035f, int n = 12)
    {
        var (points, patches) = bptPath is null ? EmbeddedTeapotPatches() : LoadBezierPatches(bptPath);
        return Tessellate(points, patches, n, scale);
    }

    private static float B(int k, float t) => k switch
    {
        0 => (1 - t) * (1 - t) * (1 - t),
        1 => 3 * t * (1 - t) * (1 - t),
        2 => 3 * t * t * (1 - t),
        _ => t * t * t,
    };

    private static float DB(int k, float t) => k switch
    {
        0 => -3 * (1 - t) * (1 - t),
        1 => 3 * (1 - t) * (1 - t) - 6 * t * (1 - t),
        2 => 6 * t * (1 - t) - 3 * t * t,
        _ => 3 * t * t,
    };

    private static Vector3 Eval(Vector3[] cp, float u, float v)
    {
        Vector3 p = Vector3.Zero;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) p += B(i, u) * B(j, v) * cp[4 * i + j];
        return p;
    }

    private static Vector3 NormalAt(Vector3[] cp, float u, float v)
    {
        for (float eps = 0; eps < 0.05f; eps = eps == 0 ? 1e-3f : eps * 4)
        {
            float uu = Math.Clamp(u, eps, 1 - eps), vv = Math.Clamp(v, eps, 1 - eps);
            Vector3 du = Vector3.Zero, dv = Vector3.Zero;
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < 4; j++)
                {
                    du += DB(i, uu) * B(j, vv) * cp[4 * i + j];
                    dv += B(i, uu) * DB(j, vv) * cp[4 * i + j];
                }
            Vector3 c = Vector3.Cross(du, dv);
            if (c.LengthSquared() > 1e-20f) return Vector3.Normalize(c);
        }
        return Vector3.UnitZ;
    }

    /// <summary>Writes a mesh as Wavefront OBJ (v, vt, vn, f v/vt/vn), readable by <see cref="Mesh.LoadObj"/>.</summary>
    public static void SaveObj(Mesh mesh, string path, string comment)
    {
        var sb = new StringBuilder();
        foreach (string line in comment.Split('\n')) sb.Append("# ").Append(line).Append('\n');
        var ci = CultureInfo.InvariantCulture;
        foreach (var p in mesh.Positions) sb.Append(ci, $"v {p.X:0.######} {p.Y:0.######} {p.Z:0.######}\n");
        foreach (var t in mesh.Uvs) sb.Append(ci, $"vt {t.X:0.######} {t.Y:0.######}\n");
        foreach (var n in mesh.Normals) sb.Append(ci, $"vn {n.X:0.#####} {n.Y:0.#####} {n.Z:0.#####}\n");
        for (int i = 0; i < mesh.Indices.Count; i += 3)
        {
            int a = mesh.Indices[i] + 1, b = mesh.Indices[i + 1] + 1, c = mesh.Indices[i + 2] + 1;
            sb.Append(ci, $"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}\n");
        }
        Directory.CreateDirectory(Path.GetDirectoryName(Path.GetFullPath(path))!);
        AtomicFile.WriteAllText(path, sb.ToString());
    }
}
