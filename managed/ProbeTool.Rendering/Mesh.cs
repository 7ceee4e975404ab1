using System.Globalization;
using System.Numerics;

namespace ProbeTool.Rendering;

/// <summary>
/// An indexed triangle mesh in its own model frame (metres): per-vertex positions, unit normals
/// and texture coordinates (OBJ convention: (0,0) is the bottom-left of a decal image).
/// Immutable once built.
/// </summary>
public sealed class Mesh
{
    /// <summary>Vertex positions in the model frame, metres.</summary>
    public IReadOnlyList<Vector3> Positions { get; }
    /// <summary>Unit vertex normals in the model frame.</summary>
    public IReadOnlyList<Vector3> Normals { get; }
    /// <summary>Vertex texture coordinates (u right, v up).</summary>
    public IReadOnlyList<Vector2> Uvs { get; }
    /// <summary>Triangle list, three vertex indices per triangle, counter-clockwise seen from outside.</summary>
    public IReadOnlyList<int> Indices { get; }

    /// <summary>Builds a mesh; all per-vertex arrays must have the same length.</summary>
    public Mesh(Vector3[] positions, Vector3[] normals, Vector2[] uvs, int[] indices)
    {
        if (normals.Length != positions.Length || uvs.Length != positions.Length)
            throw new ArgumentException("positions, normals and uvs must have the same length");
        if (indices.Length % 3 != 0)
            throw new ArgumentException("indices must hold whole triangles");
        foreach (int i in indices)
            if ((uint)i >= (uint)positions.Length)
                throw new ArgumentException($"index {i} out of range 0..{positions.Length - 1}");
        Positions = positions;
        Normals = normals;
        Uvs = uvs;
        Indices = indices;
    }

    /// <summary>
    /// A UV sphere centred on the origin with its poles on the model z axis.
    /// u runs with the azimuth from +x toward +y, v from the south pole (0) to the north pole (1).
    /// </summary>
    /// <param name="radius">Radius in metres.</param>
    /// <param name="segments">Divisions around the z axis (at least 3).</param>
    /// <param name="rings">Divisions from pole to pole (at least 2).</param>
    public static Mesh Sphere(float radius, int segments = 64, int rings = 32)
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(segments, 3);
        ArgumentOutOfRangeException.ThrowIfLessThan(rings, 2);
        var pos = new List<Vector3>();
        var nrm = new List<Vector3>();
        var uv = new List<Vector2>();
        for (int i = 0; i <= rings; i++)
        {
            double theta = Math.PI * i / rings; // from +z down
            for (int j = 0; j <= segments; j++)
            {
                double phi = 2 * Math.PI * j / segments;
                var n = new Vector3((float)(Math.Sin(theta) * Math.Cos(phi)),
                    (float)(Math.Sin(theta) * Math.Sin(phi)), (float)Math.Cos(theta));
                pos.Add(n * radius);
                nrm.Add(n);
                uv.Add(new Vector2((float)j / segments, 1f - (float)i / rings));
            }
        }
        var idx = new List<int>();
        int stride = segments + 1;
        for (int i = 0; i < rings; i++)
            for (int j = 0; j < segments; j++)
            {
                int a = i * stride + j, b = a + stride; // b is one ring further south
                // Counter-clockwise seen from outside: a, b, a+1 and a+1, b, b+1.
                if (i > 0) idx.AddRange([a, b, a + 1]);
                if (i < rings - 1) idx.AddRange([a + 1, b, b + 1]);
            }
        return new Mesh(pos.ToArray(), nrm.ToArray(), uv.ToArray(), idx.ToArray());
    }

    /// <summary>
    /// A torus around the model z axis, centred on the origin.
    /// </summary>
    /// <param name="majorRadius">Distance from the axis to the tube centre, metres.</param>
    /// <param name="minorRadius">Tube radius, metres.</param>
    /// <param name="majorSegments">Divisions around the z axis (at least 3).</param>
    /// <param name="minorSegments">Divisions around the tube (at least 3).</param>
    public static Mesh Torus(float majorRadius, float minorRadius, int majorSegments = 64, int minorSegments = 32)
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(majorSegments, 3);
        ArgumentOutOfRangeException.ThrowIfLessThan(minorSegments, 3);
        var pos = new List<Vector3>();
        var nrm = new List<Vector3>();
        var uv = new List<Vector2>();
        for (int i = 0; i <= majorSegments; i++)
        {
            double a = 2 * Math.PI * i / majorSegments;
            var radial = new Vector3((float)Math.Cos(a), (float)Math.Sin(a), 0);
            for (int j = 0; j <= minorSegments; j++)
            {
                double b = 2 * Math.PI * j / minorSegments;
                var n = radial * (float)Math.Cos(b) + Vector3.UnitZ * (float)Math.Sin(b);
                pos.Add(radial * majorRadius + n * minorRadius);
                nrm.Add(n);
                uv.Add(new Vector2((float)i / majorSegments, (float)j / minorSegments));
            }
        }
        var idx = new List<int>();
        int stride = minorSegments + 1;
        for (int i = 0; i < majorSegments; i++)
            for (int j = 0; j < minorSegments; j++)
            {
                int p = i * stride + j, q = p + stride; // q is one step further around z
                idx.AddRange([p, q, p + 1, p + 1, q, q + 1]);
            }
        return new Mesh(pos.ToArray(), nrm.ToArray(), uv.ToArray(), idx.ToArray());
    }

    /// <summary>
    /// Loads a Wavefront OBJ file: <c>v</c>, <c>vt</c>, <c>vn</c> and <c>f</c> (with
    /// <c>v</c>, <c>v/vt</c>, <c>v//vn</c>, <c>v/vt/vn</c> and negative indices); polygons are
    /// fan-triangulated; vertices without a normal get the area-weighted smooth normal of their
    /// position. Other statements (o, g, s, usemtl, mtllib, ...) are ignored. Units are taken as metres.
    /// </summary>
    /// <exception cref="InvalidDataException">Malformed input; the message names the file and line.</exception>
    public static Mesh LoadObj(string path)
    {
        var v = new List<Vector3>();
        var vt = new List<Vector2>();
        var vn = new List<Vector3>();
        // Unique (v, vt, vn) corners become vertices; -1 means "absent".
        var corners = new Dictionary<(int, int, int), int>();
        var cornerKeys = new List<(int V, int T, int N)>();
        var indices = new List<int>();

        int lineNo = 0;
        foreach (string raw in File.ReadLines(path))
        {
            lineNo++;
            string line = raw;
            int hash = line.IndexOf('#');
            if (hash >= 0) line = line[..hash];
            string[] tok = line.Split((char[]?)null, StringSplitOptions.RemoveEmptyEntries);
            if (tok.Length == 0) continue;

            InvalidDataException Bad(string what) => new($"{path}:{lineNo}: {what}: '{raw.Trim()}'");
            float Num(int i)
            {
                if (i >= tok.Length) throw Bad($"'{tok[0]}' needs more numbers");
                if (!float.TryParse(tok[i], NumberStyles.Float, CultureInfo.InvariantCulture, out float f) || !float.IsFinite(f))
                    throw Bad($"'{tok[i]}' is not a number");
                return f;
            }
            int Ref(string s, int count, string kind)
            {
                if (!int.TryParse(s, NumberStyles.AllowLeadingSign, CultureInfo.InvariantCulture, out int k) || k == 0)
                    throw Bad($"bad {kind} index '{s}'");
                int i = k > 0 ? k - 1 : count + k; // negative = relative to the end so far
                if (i < 0 || i >= count) throw Bad($"{kind} index {k} out of range (have {count})");
                return i;
            }

            switch (tok[0])
            {
                case "v": v.Add(new Vector3(Num(1), Num(2), Num(3))); break;
                case "vt": vt.Add(new Vector2(Num(1), tok.Length > 2 ? Num(2) : 0f)); break;
                case "vn":
                    var n = new Vector3(Num(1), Num(2), Num(3));
                    if (n.LengthSquared() == 0) throw Bad("zero-length normal");
                    vn.Add(Vector3.Normalize(n));
                    break;
                case "f":
                    if (tok.Length < 4) throw Bad("a face needs at least 3 vertices");
                    var face = new int[tok.Length - 1];
                    for (int c = 1; c < tok.Length; c++)
                    {
                        string[] parts = tok[c].Split('/');
                        if (parts.Length > 3) throw Bad($"bad face vertex '{tok[c]}'");
                        int pi = Ref(parts[0], v.Count, "vertex");
                        int ti = parts.Length > 1 && parts[1].Length > 0 ? Ref(parts[1], vt.Count, "texture") : -1;
                        int ni = parts.Length > 2 && parts[2].Length > 0 ? Ref(parts[2], vn.Count, "normal") : -1;
                        var key = (pi, ti, ni);
                        if (!corners.TryGetValue(key, out int vi))
                        {
                            vi = cornerKeys.Count;
                            corners.Add(key, vi);
                            cornerKeys.Add(key);
                        }
                        face[c - 1] = vi;
                    }
                    for (int k = 1; k + 1 < face.Length; k++)
                        indices.AddRange([face[0], face[k], face[k + 1]]);
                    break;
                default: break; // o, g, s, usemtl, mtllib, l, p: not needed for rendering
            }
        }
        if (indices.Count == 0) throw new InvalidDataException($"{path}: no faces");

        var positions = cornerKeys.Select(k => v[k.V]).ToArray();
        var uvs = cornerKeys.Select(k => k.T >= 0 ? vt[k.T] : Vector2.Zero).ToArray();

        // Smooth normals per position (not per corner) so uv seams do not crease the shading.
        var smooth = new Vector3[v.Count];
        for (int t = 0; t < indices.Count; t += 3)
        {
            int a = cornerKeys[indices[t]].V, b = cornerKeys[indices[t + 1]].V, c = cornerKeys[indices[t + 2]].V;
            Vector3 area2 = Vector3.Cross(v[b] - v[a], v[c] - v[a]); // length = twice the area
            smooth[a] += area2; smooth[b] += area2; smooth[c] += area2;
        }
        var normals = cornerKeys.Select(k =>
        {
            if (k.N >= 0) return vn[k.N];
            Vector3 s = smooth[k.V];
            return s.LengthSquared() > 0 ? Vector3.Normalize(s) : Vector3.UnitZ;
        }).ToArray();
        return new Mesh(positions, normals, uvs, indices.ToArray());
    }
}
