using ProbeTool.Rendering;

namespace ProbeTool.Raylib;

/// <summary>
/// GLSL 330 sources for raylib (its attribute and uniform names: vertexPosition, vertexNormal, vertexTexCoord,
/// mvp, matModel, matNormal, texture0, colDiffuse). World = marker frame M (metres, z up out of the tag).
/// The SH and film formulas are ProbeTool.Rendering's (<see cref="ShaderMaths"/>).
/// </summary>
internal static class RaylibShaders
{
    public const int MaxShadowLights = 4;

    // Texture units the plugin binds itself; 0..7 stay raylib's material maps (albedo, metalness, normal, ...).
    public const int EnvUnit = 8, ConfidenceUnit = 9, GgxUnit0 = 10, DfgUnit = 14, ShadowUnit = 15;
    public const int GgxLevels = 4;

    // Shadow visibility from the atlas of per-light depth maps (one tile per light, side by side), shared by the
    // object and background programs. The probe's lights are part of its SH already: a shadow removes the occluded
    // share of a light's irradiance, it adds nothing. A point light (two spheres) shines from its position: its share
    // moves to its direction from the shaded point and falls off as 1/r^2 from where the probe measured it.
    private const string Shadows = """
        const int MAX_SHADOWS = 4;
        const int TAPS = 32;
        uniform int uShadowCount;               // the first uShadowCount of the lights have a shadow map
        uniform int uLightCount;                // lights
        uniform vec3 uLightDir[MAX_SHADOWS];    // toward the light, M (as the probe's ball saw it)
        uniform vec4 uLightPos[MAX_SHADOWS];    // a point light: xyz its position in M, w the squared distance at
                                                // which uLightIrr holds (> 0; 0: directional)
        uniform vec3 uLightIrr[MAX_SHADOWS];    // irradiance facing the light
        uniform mat4 uLightMatrix[MAX_SHADOWS]; // M -> the light's clip space (orthographic; a point light's perspective)
        uniform float uLightSpan[MAX_SHADOWS];  // metres per unit of shadow uv and of depth [0,1]
        uniform float uPcfRadius[MAX_SHADOWS];  // kernel radius, shadow uv units
        uniform float uShadowTexel;             // 1 / tile size
        uniform sampler2D uShadow;              // depth atlas: uShadowTiles tiles in a row, light i in tile i
        uniform int uShadowTiles;

        // Vogel spiral, uniform in area over the unit disk.
        vec2 diskTap(int k) {
            float r = sqrt((float(k) + 0.5) / float(TAPS)), a = float(k) * 2.39996323;
            return r * vec2(cos(a), sin(a));
        }

        // Fraction of light i's PCF kernel that sees the light from shadow-space point s.
        float pcf(int i, vec3 s, float radius) {
            float lit = 0.0, lo = 0.5 * uShadowTexel, hi = 1.0 - 0.5 * uShadowTexel;
            for (int k = 0; k < TAPS; ++k) {
                vec2 t = clamp(s.xy + diskTap(k) * radius, vec2(lo), vec2(hi));
                float z = texture(uShadow, vec2((float(i) + t.x) / float(uShadowTiles), t.y)).r;
                // 1.0 is the clear value (no caster): receivers beyond the casters' far side have s.z > 1.
                lit += (z >= s.z || z > 0.99999) ? 1.0 : 0.0;
            }
            return lit / float(TAPS);
        }

        bool isPoint(int i) { return uLightPos[i].w > 0.0; }

        // Toward light i from p: a point light's own direction there, else the light's direction.
        vec3 lightDir(int i, vec3 p) { return isPoint(i) ? normalize(uLightPos[i].xyz - p) : uLightDir[i]; }

        // A point light's irradiance at p over the one it gives at its reference distance: 1/r^2.
        float falloff(int i, vec3 p) {
            if (!isPoint(i)) return 1.0;
            vec3 v = uLightPos[i].xyz - p;
            return uLightPos[i].w / max(dot(v, v), 1e-8);
        }

        float visibility(int i, vec3 p, vec3 n) {
            vec3 d = lightDir(i, p);
            float c = dot(n, d);
            if (c <= 0.0) return 0.0;
            if (i >= uShadowCount) return 1.0;
            // Normal offset of ~1.5 texels, more at grazing light: hides acne without detaching contacts.
            vec3 q = p + n * (uShadowTexel * uLightSpan[i] * (0.5 + 1.5 * sqrt(max(1.0 - c * c, 0.0))));
            vec4 h = uLightMatrix[i] * vec4(q, 1.0);
            vec3 s = h.xyz / h.w * 0.5 + 0.5;
            if (any(lessThan(s.xy, vec2(0.0))) || any(greaterThan(s.xy, vec2(1.0)))) return 1.0;
            // Depth bias: a texel; for a point light also the depth a surface tilted from it spans across the PCF
            // kernel (else a lit surface shadows itself in part of the kernel; measured 5-10 % on a lit ball), at
            // most 8 texels. Its depth range is the casters' sphere (near and far 2R apart), so near the casters its
            // window depth is close to metric, 1/(2R) per metre as the orthographic map's.
            float tanTilt = sqrt(max(1.0 - c * c, 0.0)) / c;
            s.z -= uShadowTexel * (1.0 + (isPoint(i) ? min(uPcfRadius[i] / uShadowTexel * tanTilt, 8.0) : 0.0));
            return pcf(i, s, uPcfRadius[i]);
        }

        // The irradiance of normal n at p from the probe's (SH) irradiance e: each point light's share moved to its
        // direction from p with its 1/r^2 fall-off, and with `shadows` the occluded fraction of each light removed.
        vec3 lightsAt(vec3 p, vec3 n, vec3 e, bool shadows) {
            for (int i = 0; i < uLightCount; ++i) {
                float c = max(dot(n, lightDir(i, p)), 0.0), v = shadows ? visibility(i, p, n) : 1.0;
                if (isPoint(i)) e += uLightIrr[i] * (v * falloff(i, p) * c - max(dot(n, uLightDir[i]), 0.0));
                else e -= (1.0 - v) * uLightIrr[i] * c;
            }
            return max(e, vec3(0.0));
        }

        // Irradiance with the lights' shadows from the unshadowed (SH) irradiance e of normal n at p.
        vec3 shadowedIrradiance(vec3 p, vec3 n, vec3 e) { return lightsAt(p, n, e, true); }

        """;

    private const string Head = "#version 330\nconst float PI = 3.14159265358979;\n" + ShaderMaths.ShIrradiance + ShaderMaths.FilmCurves + Shadows;

    public const string ObjectVertex = """
        #version 330
        in vec3 vertexPosition;
        in vec2 vertexTexCoord;
        in vec3 vertexNormal;
        uniform mat4 mvp;
        uniform mat4 matModel;
        uniform mat4 matNormal;
        out vec3 vPosM;
        out vec3 vNormalM;
        out vec2 vUv;
        void main() {
            vPosM = (matModel * vec4(vertexPosition, 1.0)).xyz;
            vNormalM = (matNormal * vec4(vertexNormal, 0.0)).xyz;
            vUv = vertexTexCoord;
            gl_Position = mvp * vec4(vertexPosition, 1.0);
        }
        """;

    // glTF metallic-roughness with image-based light: SH irradiance for the diffuse part, the probe's prefiltered
    // GGX levels and the split-sum table for the specular part, the lights' shadows on the diffuse part.
    public const string ObjectFragment = Head + """
        in vec3 vPosM;
        in vec3 vNormalM;
        in vec2 vUv;
        uniform sampler2D texture0;   // raylib's albedo map (sRGB codes)
        uniform vec4 colDiffuse;      // raylib's albedo colour (linear factor)
        uniform sampler2D uEnv;       // the world map, equirect in M, row 0 = zenith
        uniform sampler2D uConfidence;
        uniform sampler2D uGgx0;      // prefiltered radiance, one level per roughness
        uniform sampler2D uGgx1;
        uniform sampler2D uGgx2;
        uniform sampler2D uGgx3;
        uniform float uGgxRoughness[4];
        uniform float uGgxLod[4];     // 0 for true levels; a mip level when a level is the map's mip stand-in
        uniform vec3 uCameraPosM;
        uniform float uExposure;
        uniform float uMetallic;
        uniform float uRoughness;
        uniform float uSpecular;      // KHR_materials_specular factor: 0 = Lambertian only
        uniform int uApplyFilm;       // 0: write linear radiance (measurements)
        out vec4 finalColor;

        vec2 equirect(vec3 d) {
            return vec2(fract(atan(d.y, d.x) / (2.0 * PI)), acos(clamp(d.z, -1.0, 1.0)) / PI);
        }
        vec3 clean(vec3 c) { return max(mix(c, vec3(0.0), isnan(c)), vec3(0.0)); } // compression artefacts: no negative or NaN light

        // The mirror direction: the map where the ball saw it, the SH's radiance where it did not.
        vec3 mirror(vec3 r, vec2 uv) {
            float c = clamp(textureLod(uConfidence, uv, 0.0).r, 0.0, 1.0);
            return mix(shRadiance(r), clean(textureLod(uEnv, uv, 0.0).rgb), c);
        }

        // Prefiltered radiance for a roughness, linear between the levels (roughness 0 = the mirror).
        vec3 prefiltered(vec3 r, float rough) {
            vec2 uv = equirect(r);
            vec3 prev = mirror(r, uv);
            float prevR = 0.0;
            vec3 levels[4];
            levels[0] = clean(textureLod(uGgx0, uv, uGgxLod[0]).rgb);
            levels[1] = clean(textureLod(uGgx1, uv, uGgxLod[1]).rgb);
            levels[2] = clean(textureLod(uGgx2, uv, uGgxLod[2]).rgb);
            levels[3] = clean(textureLod(uGgx3, uv, uGgxLod[3]).rgb);
            for (int k = 0; k < 4; ++k) {
                if (rough <= uGgxRoughness[k])
                    return mix(prev, levels[k], (rough - prevR) / max(uGgxRoughness[k] - prevR, 1e-6));
                prev = levels[k];
                prevR = uGgxRoughness[k];
            }
            return prev;
        }

        """ + ShaderMaths.SplitSumBrdf + """
        void main() {
            vec3 n = normalize(vNormalM);
            vec3 v = normalize(uCameraPosM - vPosM);
            if (dot(n, v) < 0.0) n = -n; // back faces of open meshes
            vec4 texel = texture(texture0, vUv);
            vec3 base = srgbDecode(texel.rgb) * colDiffuse.rgb;
            float metallic = clamp(uMetallic, 0.0, 1.0), rough = clamp(uRoughness, 0.0, 1.0);
            vec3 f0 = mix(vec3(0.04 * uSpecular), base, metallic);
            float f90 = mix(uSpecular, 1.0, metallic);
            vec3 e = shadowedIrradiance(vPosM, n, shIrradiance(n));
            vec2 ab = envBrdf(max(dot(n, v), 1e-3), rough);
            vec3 spec = prefiltered(reflect(-v, n), rough) * (f0 * ab.x + f90 * ab.y);
            vec3 radiance = (1.0 - metallic) * (1.0 - f0) * base / PI * e + spec;
            finalColor = vec4(uApplyFilm != 0 ? encode(radiance * uExposure) : radiance, 1.0);
        }
        """;

    // The camera frame, drawn by raylib as a textured rectangle over the viewport, with the objects' shadows
    // composited into the real table (differential, Debevec 1998): each pixel's ray meets z = 0; the code is
    // linearised through the film, multiplied by shadowed / unshadowed irradiance of the plane and re-encoded.
    public const string BackgroundFragment = Head + """
        in vec2 fragTexCoord;
        in vec4 fragColor;
        uniform sampler2D texture0;   // the camera frame
        uniform mat4 uInvViewProj;    // clip -> M
        uniform vec4 uViewport;       // x, y, width, height in window pixels
        uniform float uHalfExtent;    // the table square that receives shadows, metres
        uniform int uRatioOnly;       // 1: write the ratio itself (measurements)
        out vec4 finalColor;
        void main() {
            vec3 code = texture(texture0, fragTexCoord).rgb;
            vec2 ndc = (gl_FragCoord.xy - uViewport.xy) / uViewport.zw * 2.0 - 1.0;
            vec4 a = uInvViewProj * vec4(ndc, -1.0, 1.0), b = uInvViewProj * vec4(ndc, 1.0, 1.0);
            vec3 origin = a.xyz / a.w, ray = b.xyz / b.w - origin;
            float t = -origin.z / ray.z;
            vec3 p = origin + t * ray;
            bool table = t > 0.0 && abs(p.x) <= uHalfExtent && abs(p.y) <= uHalfExtent;
            vec3 ratio = vec3(1.0);
            if (table && uShadowCount > 0) {
                const vec3 up = vec3(0.0, 0.0, 1.0);
                vec3 probe = shIrradiance(up), full = lightsAt(p, up, probe, false); // the table without the objects
                ratio = clamp(shadowedIrradiance(p, up, probe) / max(full, vec3(1e-6)), 0.0, 1.0);
            }
            if (uRatioOnly != 0) { finalColor = vec4(table ? ratio : vec3(-1.0), 1.0); return; }
            finalColor = vec4(encode(decode(code) * ratio), 1.0);
        }
        """;

    // raylib's own vertex shader for 2D batches (DrawTexturePro), with the fragment below.
    public const string BackgroundVertex = """
        #version 330
        in vec3 vertexPosition;
        in vec2 vertexTexCoord;
        in vec4 vertexColor;
        out vec2 fragTexCoord;
        out vec4 fragColor;
        uniform mat4 mvp;
        void main() {
            fragTexCoord = vertexTexCoord;
            fragColor = vertexColor;
            gl_Position = mvp * vec4(vertexPosition, 1.0);
        }
        """;

    public const string DepthVertex = """
        #version 330
        in vec3 vertexPosition;
        uniform mat4 mvp;
        void main() { gl_Position = mvp * vec4(vertexPosition, 1.0); }
        """;

    public const string DepthFragment = """
        #version 330
        out vec4 finalColor;
        void main() { finalColor = vec4(1.0); }
        """;
}
