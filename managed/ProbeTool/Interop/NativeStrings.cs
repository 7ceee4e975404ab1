namespace ProbeTool.Interop;

// UTF-8 copies of optional strings for one native call (freed together on Dispose).
internal sealed class NativeStrings : IDisposable
{
    private readonly List<nint> _owned = [];

    public nint Add(string? s)
    {
        if (s is null) return 0;
        nint p = System.Runtime.InteropServices.Marshal.StringToCoTaskMemUTF8(s);
        _owned.Add(p);
        return p;
    }

    public void Dispose()
    {
        foreach (nint p in _owned) System.Runtime.InteropServices.Marshal.FreeCoTaskMem(p);
    }
}
