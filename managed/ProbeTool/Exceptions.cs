namespace ProbeTool;

/// <summary>The status a native call returned (<c>pt_status</c>).</summary>
public enum ProbeToolStatus
{
    /// <summary>PT_OK.</summary>
    Ok = 0,
    /// <summary>PT_ERROR_INVALID_ARGUMENT: a NULL, out of range or inconsistent argument.</summary>
    InvalidArgument = 1,
    /// <summary>PT_ERROR_IO: a file could not be opened, read or written.</summary>
    IO = 2,
    /// <summary>PT_ERROR_FORMAT: a file was read but a field in it is wrong.</summary>
    Format = 3,
    /// <summary>PT_ERROR_BUFFER_TOO_SMALL: an output capacity is smaller than needed.</summary>
    BufferTooSmall = 4,
    /// <summary>PT_ERROR_NOT_FOUND: what was searched for (marker, sphere) is not there.</summary>
    NotFound = 5,
    /// <summary>PT_ERROR_CANCELLED: a progress callback asked to stop.</summary>
    Cancelled = 6,
    /// <summary>PT_ERROR_INTERNAL: a bug or an exhausted resource.</summary>
    Internal = 7,
}

/// <summary>
/// Base of every error the native plugin reports. <see cref="Exception.Message"/> is the
/// native message (<c>pt_last_error()</c>), which names the argument, file or field at fault.
/// </summary>
public class ProbeToolException : Exception
{
    /// <summary>The native status.</summary>
    public ProbeToolStatus Status { get; }

    /// <summary>The text of <c>pt_last_error()</c> right after the failed call ("" if none).</summary>
    public string NativeMessage { get; }

    /// <summary>Creates an exception for <paramref name="status"/> with the native message.</summary>
    public ProbeToolException(ProbeToolStatus status, string nativeMessage)
        : base(ComposeMessage(status, nativeMessage))
    {
        Status = status;
        NativeMessage = nativeMessage ?? "";
    }

    /// <summary>Creates an exception with a managed message (no native call failed).</summary>
    protected ProbeToolException(ProbeToolStatus status, string nativeMessage, string message, Exception? inner)
        : base(message, inner)
    {
        Status = status;
        NativeMessage = nativeMessage ?? "";
    }

    private static string ComposeMessage(ProbeToolStatus status, string nativeMessage) =>
        string.IsNullOrEmpty(nativeMessage) ? $"native call failed with {StatusName(status)} (no message)" : nativeMessage;

    /// <summary>The C name of a status, "PT_ERROR_IO" (managed copy of pt_status_name).</summary>
    public static string StatusName(ProbeToolStatus status) => status switch
    {
        ProbeToolStatus.Ok => "PT_OK",
        ProbeToolStatus.InvalidArgument => "PT_ERROR_INVALID_ARGUMENT",
        ProbeToolStatus.IO => "PT_ERROR_IO",
        ProbeToolStatus.Format => "PT_ERROR_FORMAT",
        ProbeToolStatus.BufferTooSmall => "PT_ERROR_BUFFER_TOO_SMALL",
        ProbeToolStatus.NotFound => "PT_ERROR_NOT_FOUND",
        ProbeToolStatus.Cancelled => "PT_ERROR_CANCELLED",
        ProbeToolStatus.Internal => "PT_ERROR_INTERNAL",
        _ => $"pt_status({(int)status})",
    };

    /// <summary>The typed exception for a failed status.</summary>
    public static ProbeToolException FromStatus(ProbeToolStatus status, string nativeMessage) => status switch
    {
        ProbeToolStatus.InvalidArgument => new ProbeToolArgumentException(nativeMessage),
        ProbeToolStatus.IO => new ProbeToolIOException(nativeMessage),
        ProbeToolStatus.Format => new ProbeToolFormatException(nativeMessage),
        ProbeToolStatus.BufferTooSmall => new BufferTooSmallException(nativeMessage),
        ProbeToolStatus.NotFound => new NotFoundException(nativeMessage),
        ProbeToolStatus.Cancelled => new OperationCanceledByUserException(nativeMessage),
        ProbeToolStatus.Internal => new ProbeToolInternalException(nativeMessage),
        _ => new ProbeToolException(status, nativeMessage),
    };
}

/// <summary>PT_ERROR_INVALID_ARGUMENT: a NULL, out of range or inconsistent argument.</summary>
public sealed class ProbeToolArgumentException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.InvalidArgument, nativeMessage);

/// <summary>PT_ERROR_IO: a file could not be opened, read or written.</summary>
public sealed class ProbeToolIOException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.IO, nativeMessage);

/// <summary>PT_ERROR_FORMAT: a file was read but a field in it is wrong.</summary>
public sealed class ProbeToolFormatException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.Format, nativeMessage);

/// <summary>PT_ERROR_BUFFER_TOO_SMALL: an output capacity is smaller than needed (the message says the size).</summary>
public sealed class BufferTooSmallException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.BufferTooSmall, nativeMessage);

/// <summary>PT_ERROR_NOT_FOUND: what was searched for (marker, sphere) is not there.</summary>
public sealed class NotFoundException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.NotFound, nativeMessage);

/// <summary>
/// PT_ERROR_CANCELLED: a progress callback asked to stop. When the stop came from a
/// <see cref="CancellationToken"/>, the API throws <see cref="OperationCanceledException"/>
/// instead, with this exception as its inner exception.
/// </summary>
public sealed class OperationCanceledByUserException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.Cancelled, nativeMessage);

/// <summary>PT_ERROR_INTERNAL: a bug in the plugin or an exhausted resource.</summary>
public sealed class ProbeToolInternalException(string nativeMessage)
    : ProbeToolException(ProbeToolStatus.Internal, nativeMessage);

/// <summary>
/// The loaded native library's major version differs from the one these bindings were built
/// for (<see cref="NativeVersion.ExpectedMajor"/>).
/// </summary>
public sealed class ProbeToolVersionException : Exception
{
    /// <summary>Version of the native library that was found.</summary>
    public Version NativeVersion { get; }

    /// <summary>Major version the bindings need.</summary>
    public int ExpectedMajor { get; }

    /// <summary>Path of the library that was found.</summary>
    public string LibraryPath { get; }

    /// <summary>Creates the exception.</summary>
    public ProbeToolVersionException(Version nativeVersion, int expectedMajor, string libraryPath)
        : base($"libprobetool {nativeVersion} was loaded from {libraryPath}, but these bindings " +
               $"(ProbeTool {typeof(ProbeToolVersionException).Assembly.GetName().Version}) need native major version " +
               $"{expectedMajor} (any {expectedMajor}.x). Rebuild the native library from the same source tree " +
               "(cmake --build build), or point PROBETOOL_NATIVE_PATH at a matching libprobetool.so.")
    {
        NativeVersion = nativeVersion;
        ExpectedMajor = expectedMajor;
        LibraryPath = libraryPath;
    }
}
