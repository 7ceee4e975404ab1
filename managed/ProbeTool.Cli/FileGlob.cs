using System.Text;
using System.Text.RegularExpressions;

namespace ProbeTool.Cli;

/// <summary>
/// Shell globs for file options (<c>--images</c>), as bash expands them: <c>*</c> any run,
/// <c>?</c> exactly one character, <c>[0-9]</c> / <c>[abc]</c> a class, <c>[!x]</c> or
/// <c>[^x]</c> its negation, <c>{a,b}</c> alternatives (nested), <c>\</c> escapes the next
/// character. Case-sensitive; <c>*</c> and <c>?</c> do not match a leading '.' (hidden files);
/// wildcards work in folder parts too (<c>shots/*/left*.jpg</c>). Quoting the glob keeps the
/// shell from expanding it first, so the same rules hold on every shell and on Windows.
/// </summary>
public static class FileGlob
{
    /// <summary>True when <paramref name="pattern"/> holds a wildcard or a brace list (so it is not one literal path).</summary>
    public static bool IsPattern(string pattern)
    {
        var alternatives = ExpandBraces(pattern);
        return alternatives.Count > 1 || HasWildcard(pattern) || alternatives[0] != Unescape(alternatives[0]);
    }

    /// <summary>
    /// The existing files <paramref name="pattern"/> names, full paths sorted ordinally, without
    /// duplicates. A brace alternative without wildcards names a file that must exist; one that
    /// does not is returned in <paramref name="missing"/>.
    /// </summary>
    public static List<string> Expand(string pattern, out List<string> missing)
    {
        var found = new SortedSet<string>(StringComparer.Ordinal);
        missing = [];
        foreach (string alternative in ExpandBraces(pattern))
        {
            if (!HasWildcard(alternative))
            {
                string literal = Unescape(alternative);
                if (File.Exists(literal)) found.Add(Path.GetFullPath(literal));
                else missing.Add(literal);
                continue;
            }
            int before = found.Count;
            foreach (string f in Match(alternative)) found.Add(f);
            // As bash without failglob: a glob that matches nothing names itself, so a file
            // literally called "photo[1].jpg" is still found.
            if (found.Count == before && File.Exists(alternative)) found.Add(Path.GetFullPath(alternative));
        }
        return [.. found];
    }

    /// <summary>Whether one file name matches one glob component (no '/', no braces).</summary>
    public static bool MatchesName(string component, string name) =>
        (!name.StartsWith('.') || component.StartsWith('.')) && ComponentRegex(component).IsMatch(name);

    /// <summary>Brace expansion as bash does it: <c>a{b,c{d,e}}f</c> gives abf, acdf, acef; a brace without a comma stays literal.</summary>
    public static List<string> ExpandBraces(string pattern)
    {
        int open = -1, depth = 0;
        var commas = new List<int>();
        for (int i = 0; i < pattern.Length; ++i)
        {
            char c = pattern[i];
            if (c == '\\') { ++i; continue; }
            if (c == '{')
            {
                if (depth++ == 0) { open = i; commas.Clear(); }
            }
            else if (c == ',' && depth == 1) commas.Add(i);
            else if (c == '}' && depth > 0 && --depth == 0)
            {
                if (commas.Count == 0) continue;  // "{a}" is literal, as in bash
                string head = pattern[..open], tail = pattern[(i + 1)..];
                var bounds = new List<int> { open };
                bounds.AddRange(commas);
                bounds.Add(i);
                var result = new List<string>();
                for (int k = 0; k + 1 < bounds.Count; ++k)
                {
                    string choice = pattern[(bounds[k] + 1)..bounds[k + 1]];
                    result.AddRange(ExpandBraces(head + choice + tail));
                }
                return result;
            }
        }
        return [pattern];
    }

    private static bool HasWildcard(string pattern)
    {
        for (int i = 0; i < pattern.Length; ++i)
        {
            if (pattern[i] == '\\') { ++i; continue; }
            if (pattern[i] is '*' or '?') return true;
            if (pattern[i] == '[' && ClassEnd(pattern, i) > 0) return true;
        }
        return false;
    }

    private static string Unescape(string s)
    {
        var b = new StringBuilder(s.Length);
        for (int i = 0; i < s.Length; ++i)
        {
            if (s[i] == '\\' && i + 1 < s.Length) ++i;
            b.Append(s[i]);
        }
        return b.ToString();
    }

    // Where the class opened at `open` ends (its ']'), or -1 when it does not close: then the
    // '[' is a literal character, as in bash. A ']' right after "[" or "[!" is a member.
    private static int ClassEnd(string s, int open)
    {
        int i = open + 1;
        if (i < s.Length && s[i] is '!' or '^') ++i;
        if (i < s.Length && s[i] == ']') ++i;
        for (; i < s.Length; ++i)
        {
            if (s[i] == '\\') { ++i; continue; }
            if (s[i] == '/') return -1;
            if (s[i] == ']') return i;
        }
        return -1;
    }

    private static Regex ComponentRegex(string component)
    {
        var r = new StringBuilder("^");
        for (int i = 0; i < component.Length; ++i)
        {
            char c = component[i];
            if (c == '\\' && i + 1 < component.Length) r.Append(Regex.Escape(component[++i].ToString()));
            else if (c == '*') r.Append(".*");
            else if (c == '?') r.Append('.');
            else if (c == '[' && ClassEnd(component, i) is int end and > 0)
            {
                int j = i + 1;
                r.Append('[');
                if (component[j] is '!' or '^') { r.Append('^'); ++j; }
                int first = j;
                for (; j < end; ++j)
                {
                    char m = component[j];
                    bool escaped = m == '\\' && j + 1 < end;
                    if (escaped) m = component[++j];
                    // '-' between two members is a range; first or last it is a plain character.
                    if (m == '-' && !escaped && j > first && j + 1 < end) r.Append('-');
                    else r.Append(m is '\\' or ']' or '[' or '^' or '-' ? "\\" + m : m.ToString());
                }
                r.Append(']');
                i = end;
            }
            else r.Append(Regex.Escape(c.ToString()));
        }
        return new Regex(r.Append('$').ToString(), RegexOptions.CultureInvariant);
    }

    // Walks the pattern's folder parts: a literal part is entered directly, a wildcard part
    // against the folder's entries; the last part against files.
    private static IEnumerable<string> Match(string pattern)
    {
        string normalised = pattern;
        bool rooted = Path.IsPathRooted(pattern);
        string root = rooted ? Path.GetPathRoot(pattern)! : ".";
        string rest = rooted ? normalised[root.Length..] : normalised;
        string[] parts = rest.Split('/', StringSplitOptions.RemoveEmptyEntries);
        var folders = new List<string> { root };
        for (int p = 0; p < parts.Length; ++p)
        {
            bool last = p == parts.Length - 1;
            string part = parts[p];
            var next = new List<string>();
            foreach (string folder in folders)
            {
                if (!HasWildcard(part))
                {
                    string path = Path.Combine(folder, Unescape(part));
                    if (last ? File.Exists(path) : Directory.Exists(path)) next.Add(path);
                    continue;
                }
                if (!Directory.Exists(folder)) continue;
                var entries = last ? Directory.EnumerateFiles(folder) : Directory.EnumerateDirectories(folder);
                next.AddRange(entries.Where(e => MatchesName(part, Path.GetFileName(e))));
            }
            folders = next;
        }
        return folders.Select(Path.GetFullPath);
    }
}
