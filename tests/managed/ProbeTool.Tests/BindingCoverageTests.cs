using System.Reflection;
using System.Runtime.InteropServices;
using System.Text.RegularExpressions;

namespace ProbeTool.Tests;

/// <summary>Every function the C ABI exports has a managed [LibraryImport] or a reason in the header for not having one.</summary>
public class BindingCoverageTests
{
    private static string Header => File.ReadAllText(Path.Combine(TestSupport.RepoRoot, "native", "include", "probetool", "probetool.h"));

    private static SortedSet<string> Exported()
    {
        // Declarations may wrap: PT_API <type> name( ... );
        var names = Regex.Matches(Header, @"\bPT_API\s+[^;(]*?\b(pt_[a-z0-9_]+)\s*\(").Select(m => m.Groups[1].Value);
        return new SortedSet<string>(names);
    }

    private static SortedSet<string> Bound()
    {
        // The source generator keeps [LibraryImport] on the partial declarations; read the entry points from them.
        var methods = typeof(LightProbe).Assembly.GetType("ProbeTool.Interop.NativeMethods", throwOnError: true)!
            .GetMethods(BindingFlags.Static | BindingFlags.Public | BindingFlags.NonPublic);
        var names = new SortedSet<string>();
        foreach (var m in methods)
        {
            var import = m.GetCustomAttribute<LibraryImportAttribute>();
            if (import is null || import.LibraryName != "probetool") continue;
            names.Add(import.EntryPoint ?? m.Name);
        }
        return names;
    }

    private static SortedSet<string> Excused() => new(Regex.Matches(Header, @"no managed binding \([^)]*\): ([^*]*)\*/")
        .SelectMany(m => m.Groups[1].Value.Split(',', StringSplitOptions.TrimEntries | StringSplitOptions.RemoveEmptyEntries)));

    [Test]
    public void EveryExportedFunctionIsBoundOrExcused()
    {
        var exported = Exported();
        var bound = Bound();
        var excused = Excused();
        TestContext.Out.WriteLine($"{exported.Count} exported, {bound.Count} bound, {excused.Count} excused in the header");
        Assert.That(exported.Count, Is.GreaterThan(100), "the header parse found the declarations");
        Assert.That(exported.Except(bound).Except(excused), Is.Empty, "exported without a binding or a reason in probetool.h");
        Assert.That(bound.Except(exported), Is.Empty, "bindings of functions the header does not declare");
        Assert.That(excused.Intersect(bound), Is.Empty, "excused in the header but bound after all: drop the excuse");
        Assert.That(excused.Except(exported), Is.Empty, "excuses naming functions the header does not declare");
    }
}
