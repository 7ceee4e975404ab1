using System.Text.RegularExpressions;

namespace ProbeTool.Interop;

/// <summary>
/// The Debian packages libprobetool.so links (Debian 12; its NEEDED entries), so that a missing one is reported at
/// load by name ("libmrcal.so.2: not found: apt-get install libmrcal2") rather than as a bare DllNotFoundException.
/// Keep in step with scripts/install-deps.sh and the package description.
/// </summary>
internal static partial class NativeDependencies
{
    public static readonly IReadOnlyDictionary<string, string> DebianPackages = new Dictionary<string, string>
    {
        ["libOpenEXR-3_1.so.30"] = "libopenexr-3-1-30",
        ["libopencv_core.so.406"] = "libopencv-core406",
        ["libopencv_imgproc.so.406"] = "libopencv-imgproc406",
        ["libopencv_imgcodecs.so.406"] = "libopencv-imgcodecs406",
        ["libopencv_calib3d.so.406"] = "libopencv-calib3d406",
        ["libopencv_videoio.so.406"] = "libopencv-videoio406",
        ["libmrcal.so.2"] = "libmrcal2",
        ["libexiv2.so.27"] = "libexiv2-27",
        ["libraw_r.so.20"] = "libraw20",
        ["libtiff.so.6"] = "libtiff6",
        ["libjpeg.so.62"] = "libjpeg62-turbo",
        ["libapriltag.so.3"] = "libapriltag3",
        ["libglog.so.1"] = "libgoogle-glog0v6",
        ["libspqr.so.2"] = "libspqr2",
        ["libcholmod.so.3"] = "libcholmod3",
        ["libcxsparse.so.3"] = "libcxsparse3",
        ["liblapack.so.3"] = "liblapack3",
        ["libf77blas.so.3"] = "libatlas3-base",
        ["libceres.so.3"] = "libceres3",
    };

    [GeneratedRegex(@"(?<lib>[A-Za-z0-9_.+-]+\.so(\.[0-9]+)*): cannot open shared object file")]
    private static partial Regex MissingLibrary();

    /// <summary>
    /// The missing library dlerror names in <paramref name="loaderMessage"/> and what to install, or null when the
    /// message is not about a missing library.
    /// </summary>
    public static string? Explain(string loaderMessage)
    {
        var m = MissingLibrary().Match(loaderMessage);
        if (!m.Success) return null;
        string lib = m.Groups["lib"].Value;
        return DebianPackages.TryGetValue(lib, out string? package)
            ? $"{lib}: not found: apt-get install {package}"
            : $"{lib}: not found: install the package that ships it (apt-file search {lib})";
    }
}
