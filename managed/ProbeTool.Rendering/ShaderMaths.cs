namespace ProbeTool.Rendering;

/// <summary>
/// GLSL 330 functions shared by this renderer and the Raylib plugin (ProbeTool.Raylib), so each formula has one copy.
/// Each snippet declares the uniforms it reads and ends with a newline; the including shader defines
/// <c>const float PI</c> before <see cref="ShIrradiance"/>.
/// </summary>
public static class ShaderMaths
{
    /// <summary>
    /// <c>uniform vec3 uSh[9]</c> (radiance SH9 in M, the layout of <see cref="IblRenderer.SetIrradianceSH"/>),
    /// <c>shIrradiance(n)</c> (irradiance of a surface of normal n) and <c>shRadiance(d)</c> (the SH's radiance seen along d).
    /// </summary>
    public const string ShIrradiance = """
        uniform vec3 uSh[9];          // radiance SH9, RGB, in M

        // Ramamoorthi & Hanrahan: E(n) = sum_l A_l sum_m L_lm Y_lm(n).
        vec3 shIrradiance(vec3 n) {
            const float A0 = PI, A1 = 2.0 * PI / 3.0, A2 = PI / 4.0;
            vec3 e = A0 * 0.282095 * uSh[0];
            e += A1 * 0.488603 * (n.y * uSh[1] + n.z * uSh[2] + n.x * uSh[3]);
            e += A2 * (1.092548 * (n.x * n.y * uSh[4] + n.y * n.z * uSh[5] + n.x * n.z * uSh[7])
                     + 0.315392 * (3.0 * n.z * n.z - 1.0) * uSh[6]
                     + 0.546274 * (n.x * n.x - n.y * n.y) * uSh[8]);
            return max(e, vec3(0.0)); // SH ringing can go negative; light cannot
        }

        // The band-limited radiance itself, sum_lm L_lm Y_lm(d): what fills the map where the ball saw nothing.
        vec3 shRadiance(vec3 d) {
            vec3 l = 0.282095 * uSh[0] + 0.488603 * (d.y * uSh[1] + d.z * uSh[2] + d.x * uSh[3])
                   + 1.092548 * (d.x * d.y * uSh[4] + d.y * d.z * uSh[5] + d.x * d.z * uSh[7])
                   + 0.315392 * (3.0 * d.z * d.z - 1.0) * uSh[6] + 0.546274 * (d.x * d.x - d.y * d.y) * uSh[8];
            return max(l, vec3(0.0));
        }

        """;

    /// <summary>
    /// <c>uniform int uResponse</c> (0 linear, 1 sRGB, 2 gamma), <c>uniform float uInvGamma</c>, and the film curves
    /// <c>encode(x)</c> (linear film value in [0,1] to code in [0,1]) and <c>decode(c)</c> (its inverse), after <see cref="Film"/>.
    /// </summary>
    public const string FilmCurves = """
        uniform int uResponse;        // 0 linear, 1 sRGB, 2 gamma
        uniform float uInvGamma;

        vec3 srgbEncode(vec3 x) {
            return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), x));
        }
        vec3 srgbDecode(vec3 c) {
            return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
        }
        vec3 encode(vec3 x) { // linear film value in [0,1] -> code in [0,1]
            x = clamp(x, 0.0, 1.0);
            if (uResponse == 1) return srgbEncode(x);
            if (uResponse == 2) return pow(x, vec3(uInvGamma));
            return x;
        }
        vec3 decode(vec3 c) { // inverse of encode
            if (uResponse == 1) return srgbDecode(c);
            if (uResponse == 2) return pow(c, vec3(1.0 / uInvGamma));
            return c;
        }

        """;

    /// <summary>
    /// <c>uniform sampler2D uDfg</c> (the <see cref="Dfg"/> table: RG = scale, bias on F0, columns n.v, rows roughness)
    /// and <c>envBrdf(nv, roughness)</c>, its lookup at texel centres.
    /// </summary>
    public const string SplitSumBrdf = """
        // Split-sum environment BRDF (scale, bias on F0), from the table integrated at start-up.
        uniform sampler2D uDfg;
        vec2 envBrdf(float nv, float roughness) {
            const float n = 32.0; // texel centres at (i + 0.5) / n hold nv = (i + 0.5) / n
            return texture(uDfg, vec2(nv, roughness) * (n - 1.0) / n + 0.5 / n).rg;
        }

        """;
}
