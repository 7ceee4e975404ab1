namespace ProbeTool.Interop;

/// <summary>Turns a <c>pt_status</c> into the matching <see cref="ProbeToolException"/>.</summary>
internal static class Status
{
    /// <summary>
    /// Throws the typed exception for anything but PT_OK, with the message of
    /// <c>pt_last_error()</c>. Call it right after the native call, on the same thread.
    /// </summary>
    public static void Check(PtStatus status)
    {
        if (status == PtStatus.Ok)
            return;
        throw ProbeToolException.FromStatus((ProbeToolStatus)status, NativeMethods.LastError());
    }
}
