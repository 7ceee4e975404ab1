using System.Reflection;
using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;
using System.Text.Json;
using ProbeTool.Interop;

namespace ProbeTool.Tests;

/// <summary>
/// Every [StructLayout] mirror of a probetool.h struct against the C compiler's layout:
/// build/native/struct_layouts.json, printed by a program generated from the header
/// (scripts/struct_layouts.py, docs/formats.md). No size or offset is typed in here.
/// </summary>
public class StructLayoutTests
{
    // C structs no binding passes across the ABI (the managed side uses the higher-level
    // calls that take them internally). A mirror added later is checked like the others.
    private static readonly string[] NotMirrored =
        ["pt_light_tracker_options", "pt_marker_options", "pt_marker_result", "pt_sphere_options", "pt_sphere_result"];

    private sealed record CField(string Name, int Offset);
    private sealed record CStruct(string Name, int Size, CField[] Fields);

    private static readonly Lazy<CStruct[]> Layouts = new(LoadLayouts);

    private static CStruct[] LoadLayouts()
    {
        // The table of the build tree whose library the bindings load.
        string dir = Path.GetDirectoryName(NativeLibraryInfo.LoadedPath) ?? "";
        string path = Path.Combine(dir, "struct_layouts.json");
        if (!File.Exists(path))
            path = Path.Combine(TestSupport.RepoRoot, "build", "native", "struct_layouts.json");
        Assert.That(File.Exists(path), Is.True, $"{path} is missing: `make native` generates it");
        using var doc = JsonDocument.Parse(File.ReadAllText(path));
        return doc.RootElement.GetProperty("structs").EnumerateArray().Select(s => new CStruct(
            s.GetProperty("name").GetString()!,
            s.GetProperty("size").GetInt32(),
            s.GetProperty("fields").EnumerateArray()
                .Select(f => new CField(f.GetProperty("name").GetString()!, f.GetProperty("offset").GetInt32())).ToArray()))
            .ToArray();
    }

    // pt_hdr_direction_merge_report -> PtHdrDirectionMergeReport, the mirrors' naming rule.
    private static string MirrorName(string cName) =>
        string.Concat(cName.Split('_').Select(p => p.Length == 0 ? p : char.ToUpperInvariant(p[0]) + p[1..]));

    private static readonly Dictionary<string, Type> Mirrors = typeof(NativeImage).Assembly.GetTypes()
        .Where(t => t.IsValueType && t.Name.StartsWith("Pt") && t.StructLayoutAttribute?.Value == LayoutKind.Sequential
                    && !t.IsNested)
        .ToDictionary(t => t.Name);

    public static IEnumerable<string> CStructNames() => LoadLayouts().Select(s => s.Name);

    [Test]
    public void TheTableHasTheHeadersStructs()
    {
        // A parser that lost structs would make every other test here pass vacuously.
        string header = File.ReadAllText(Path.Combine(TestSupport.RepoRoot, "native", "include", "probetool", "probetool.h"));
        int typedefs = System.Text.RegularExpressions.Regex.Matches(header, @"typedef\s+struct\s+\w+\s*\{").Count;
        Assert.That(Layouts.Value, Has.Length.EqualTo(typedefs));
        Assert.That(Layouts.Value.All(s => s.Size > 0 && s.Fields.Length > 0), Is.True);
        foreach (string name in NotMirrored)
            Assert.That(Layouts.Value.Select(s => s.Name), Does.Contain(name), "NotMirrored names a struct the header no longer has");
    }

    [TestCaseSource(nameof(CStructNames))]
    public void MirrorHasTheCSizeAndEveryFieldAtItsCOffset(string cName)
    {
        CStruct c = Layouts.Value.Single(s => s.Name == cName);
        if (!Mirrors.TryGetValue(MirrorName(cName), out Type? mirror))
        {
            Assert.That(NotMirrored, Does.Contain(cName), $"{cName} has no mirror {MirrorName(cName)} and is not listed as unmirrored");
            return;
        }
        Assert.That(Marshal.SizeOf(mirror), Is.EqualTo(c.Size), $"Marshal.SizeOf({mirror.Name})");
        var unsafeSizeOf = typeof(Unsafe).GetMethod(nameof(Unsafe.SizeOf))!.MakeGenericMethod(mirror);
        Assert.That(unsafeSizeOf.Invoke(null, null), Is.EqualTo(c.Size), $"Unsafe.SizeOf<{mirror.Name}>");
        var managedFields = mirror.GetFields(BindingFlags.Instance | BindingFlags.Public | BindingFlags.NonPublic)
            .Select(f => f.Name).ToArray();
        Assert.That(managedFields, Is.EquivalentTo(c.Fields.Select(f => f.Name).ToArray()),
            $"{mirror.Name}'s fields against {cName}'s");
        foreach (CField f in c.Fields)
            Assert.That((int)Marshal.OffsetOf(mirror, f.Name), Is.EqualTo(f.Offset), $"{mirror.Name}.{f.Name}");
    }
}
