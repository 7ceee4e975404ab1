namespace ProbeTool.Rendering;

/// <summary>GLSL 330 core sources. Frames: "M" = marker frame (world), see docs/conventions.md.</summary>
internal static class Shaders
{
    public const int MaxLights = 8;
    public const int DiskTaps = 32;

    // Full-screen triangle from gl_VertexID; needs no vertex buffer.
    public const string FullScreenVertex = """
        #version 330 core
        void main() {
            vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
            gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
        }
        """;

    // The camera image is already "filmed": shown as is. Texture row 0 is the image's top row,
    // which must land at the top of the viewport (GL window y = height).
    public const string BackgroundFragment = """
        #version 330 core
        uniform sampler2D uBackground;
        uniform vec2 uViewport;       // size of the viewport
        uniform vec2 uOrigin;         // its lower-left corner in window coordinates
        out vec4 fragColor;
        void main() {
            vec2 f = (gl_FragCoord.xy - uOrigin) / uViewport;
            fragColor = vec4(texture(uBackground, vec2(f.x, 1.0 - f.y)).rgb, 1.0);
        }
        """;

    // Shared by the objects and the ground: film, SH irradiance, shadow visibility.
    private const string Common = """
        const float PI = 3.14159265358979;
        const int MAX_LIGHTS = 8;
        const int TAPS = 32;
        uniform int uLightCount;
        uniform int uShadowCount;     // the first uShadowCount lights have a shadow map
        uniform vec3 uLightDir[MAX_LIGHTS];    // toward the light, M
        uniform vec4 uLightPos[MAX_LIGHTS];    // a point light: xyz its position in M, w = the squared distance at
                                               // which uLightIrr holds (> 0; 0: directional)
        uniform vec3 uLightIrr[MAX_LIGHTS];    // irradiance facing the light
        uniform float uLightTan[MAX_LIGHTS];   // tan(angular radius)
        uniform mat4 uLightMatrix[MAX_LIGHTS]; // M -> light's orthographic clip space
        uniform float uLightSpan[MAX_LIGHTS];  // metres per unit of shadow uv and of depth [0,1]
        uniform float uPcfRadius[MAX_LIGHTS];  // PCF kernel radius, shadow uv units
        uniform int uShadowMethod;    // 0 none, 1 PCF, 2 PCSS
        uniform float uTexel;         // 1 / shadow map size
        uniform vec2 uDisk[TAPS];     // Vogel disk, unit radius, uniform in area
        uniform sampler2DArrayShadow uShadowCmp;
        uniform sampler2DArray uShadowDepth;

        """ + ShaderMaths.ShIrradiance + """
        // The probe's irradiance map E(n) (native, from its SH of the order it chose), equirect in M;
        // without one, the SH9 above.
        uniform sampler2D uIrradianceMap;
        uniform bool uHasIrradianceMap;
        vec3 irradiance(vec3 n) {
            if (!uHasIrradianceMap) return shIrradiance(n);
            vec2 uv = vec2(fract(atan(n.y, n.x) / (2.0 * PI)), acos(clamp(n.z, -1.0, 1.0)) / PI);
            return textureLod(uIrradianceMap, uv, 0.0).rgb;
        }

        // Fraction of the shadow map's kernel (radius in uv) that sees the light, hardware 2x2 PCF per tap.
        float pcf(int i, vec2 uv, float zr, float radius) {
            float sum = 0.0;
            for (int k = 0; k < TAPS; ++k)
                sum += texture(uShadowCmp, vec4(uv + uDisk[k] * radius, float(i), zr));
            return sum / float(TAPS);
        }

        // Visibility of light i from point p (normal n), 1 = fully lit. Shadow uv and depth share one
        // metric scale (uLightSpan), so lateral offsets are depth differences times tan(radius).
        // Toward light i from p: a point light's own direction there, else the light's direction.
        vec3 lightDir(int i, vec3 p) {
            return uLightPos[i].w > 0.0 ? normalize(uLightPos[i].xyz - p) : uLightDir[i];
        }

        // A point light's irradiance at p over the one it gives at its reference distance: 1/r^2.
        float falloff(int i, vec3 p) {
            if (uLightPos[i].w <= 0.0) return 1.0;
            vec3 v = uLightPos[i].xyz - p;
            return uLightPos[i].w / max(dot(v, v), 1e-8);
        }

        float visibility(int i, vec3 p, vec3 n) {
            if (uShadowMethod == 0 || i >= uShadowCount) return 1.0;
            vec3 d = lightDir(i, p);
            float c = dot(n, d);
            // Normal offset of ~1.5 texels, more at grazing light: hides acne without detaching contacts.
            vec3 q = p + n * (uTexel * uLightSpan[i] * (0.5 + 1.5 * sqrt(max(1.0 - c * c, 0.0))));
            // A point light's map is a perspective one (w != 1); its depth is not metric, so PCF only.
            vec4 h = uLightMatrix[i] * vec4(q, 1.0);
            vec3 s = h.xyz / h.w * 0.5 + 0.5;
            if (any(lessThan(s.xy, vec2(0.0))) || any(greaterThan(s.xy, vec2(1.0)))) return 1.0;
            float zr = s.z - (uLightPos[i].w > 0.0 ? 0.0 : uTexel);
            if (uShadowMethod == 1 || uLightPos[i].w > 0.0) return pcf(i, s.xy, zr, uPcfRadius[i]);
            // PCSS: a blocker at depth zb seen through the light's disk shadows a disk of radius
            // (zr - zb) tan(a) around s; search where blockers could be (zb >= 0), with every tap:
            // at the outer edge of a penumbra the blockers are a thin sliver of the search disk.
            float tanA = uLightTan[i];
            float search = max(max(zr, 0.0) * tanA, 2.0 * uTexel);
            float blockers = 0.0, sumZ = 0.0;
            for (int k = 0; k < TAPS; ++k) {
                float z = texture(uShadowDepth, vec3(s.xy + uDisk[k] * search, float(i))).r;
                // 1.0 is the clear value (no caster): receivers beyond the casters' far side have zr > 1.
                if (z < zr && z < 0.99999) { blockers += 1.0; sumZ += z; }
            }
            if (blockers == 0.0) return 1.0;
            float w = max((zr - sumZ / blockers) * tanA, 0.5 * uTexel);
            return pcf(i, s.xy, zr, w);
        }

        // Visibility of every light from p, each looked up once per fragment.
        float gVis[MAX_LIGHTS];
        vec3 gDir[MAX_LIGHTS]; // toward each light from the fragment
        float gFall[MAX_LIGHTS]; // each light's 1/r^2 fall-off at the fragment (1: directional)
        void computeVisibility(vec3 p, vec3 n) {
            for (int i = 0; i < uLightCount; ++i) {
                gDir[i] = lightDir(i, p);
                gFall[i] = falloff(i, p);
                gVis[i] = dot(n, gDir[i]) > 0.0 ? visibility(i, p, n) : 0.0;
            }
        }

        // Irradiance at the fragment (after computeVisibility) from the probe's: the SH already holds every
        // light as the probe's ball saw it (they are part of the environment). A point light's share moves to
        // its direction from the fragment and falls off as 1/r^2 from its reference distance; with `shadows`,
        // a shadow removes the occluded fraction of each light's share.
        vec3 lightsAt(vec3 n, vec3 probeIrradiance, bool shadows) {
            vec3 e = probeIrradiance;
            for (int i = 0; i < uLightCount; ++i) {
                float c = max(dot(n, gDir[i]), 0.0), v = shadows ? gVis[i] : 1.0;
                if (uLightPos[i].w > 0.0) e += uLightIrr[i] * (v * gFall[i] * c - max(dot(n, uLightDir[i]), 0.0));
                else e -= (1.0 - v) * uLightIrr[i] * c;
            }
            return max(e, vec3(0.0));
        }
        vec3 shadowedIrradiance(vec3 n, vec3 unshadowed) { return lightsAt(n, unshadowed, true); }

        """ + ShaderMaths.FilmCurves;

    // Differential compositing (Debevec 1998) on the real table: each pixel's ray meets z = 0; the
    // filmed code is linearised through the camera response, multiplied by shadowed / unshadowed
    // irradiance of the plane, and re-encoded. The table's albedo cancels in the ratio.
    public const string GroundFragment = "#version 330 core\n" + Common + """
        uniform sampler2D uBackground;
        uniform vec2 uViewport;
        uniform vec4 uIntrinsics;     // fx, fy, cx, cy
        uniform mat3 uCamToM;         // R^T
        uniform vec3 uCameraPosM;
        uniform float uHalfExtent;
        uniform bool uRatioOnly;      // write the ratio itself (for measurements)
        uniform bool uDirectOnly;     // Blinn-Phong baseline: ambient + lights, no SH shape
        uniform int uOccluderCount;   // the objects' bounding spheres, for the sky they hide from the table
        uniform vec4 uOccluders[MAX_LIGHTS]; // centre (M), radius of each object's sphere of equal volume
        out vec4 fragColor;

        // Fraction of the table's ambient irradiance that the spheres hide: the form factor of a sphere
        // seen from a plane point, (r / d)^2 cos(angle to its centre), exact while it is above the horizon;
        // the hidden sky is taken as bright as the average (combined as independent fractions).
        float skyOcclusion(vec3 p) {
            float visible = 1.0;
            for (int k = 0; k < uOccluderCount; ++k) {
                vec3 toC = uOccluders[k].xyz - p;
                float d2 = dot(toC, toC), r = uOccluders[k].w;
                float cosA = toC.z / sqrt(d2);
                visible *= 1.0 - clamp(r * r / max(d2, r * r) * max(cosA, 0.0), 0.0, 1.0);
            }
            return 1.0 - visible;
        }
        void main() {
            vec2 px = vec2(gl_FragCoord.x - 0.5, uViewport.y - gl_FragCoord.y - 0.5); // OpenCV pixel
            vec3 ray = uCamToM * vec3((px.x - uIntrinsics.z) / uIntrinsics.x, (px.y - uIntrinsics.w) / uIntrinsics.y, 1.0);
            float t = -uCameraPosM.z / ray.z;
            if (!(t > 0.0)) discard;
            vec3 p = uCameraPosM + t * ray;
            if (abs(p.x) > uHalfExtent || abs(p.y) > uHalfExtent) discard;
            const vec3 up = vec3(0.0, 0.0, 1.0);
            vec3 full = irradiance(up);
            if (uDirectOnly) {
                full = PI * 0.282095 * uSh[0];
                for (int i = 0; i < uLightCount; ++i) full += uLightIrr[i] * max(uLightDir[i].z, 0.0);
            }
            computeVisibility(p, up);
            vec3 ambient = full;
            for (int i = 0; i < uLightCount; ++i) ambient -= uLightIrr[i] * max(uLightDir[i].z, 0.0);
            vec3 lit = shadowedIrradiance(up, full) - skyOcclusion(p) * max(ambient, vec3(0.0));
            full = lightsAt(up, full, false); // the table as it is without the objects: point lights fall off too
            vec3 ratio = clamp(lit / max(full, vec3(1e-6)), 0.0, 1.0);
            if (uRatioOnly) { fragColor = vec4(ratio, 1.0); return; }
            vec2 uv = vec2(gl_FragCoord.x / uViewport.x, 1.0 - gl_FragCoord.y / uViewport.y);
            vec3 code = texture(uBackground, uv).rgb;
            fragColor = vec4(encode(decode(code) * ratio), 1.0);
        }
        """;

    public const string ObjectVertex = """
        #version 330 core
        layout(location = 0) in vec3 aPosition;
        layout(location = 1) in vec3 aNormal;
        layout(location = 2) in vec2 aUv;
        uniform mat4 uModel;       // model -> M
        uniform mat3 uNormalMatrix; // inverse transpose of uModel's 3x3
        uniform mat4 uViewProj;    // M -> clip (pinhole intrinsics and T_cm)
        out vec3 vPosM;
        out vec3 vNormalM;
        out vec2 vUv;
        void main() {
            vec4 pm = uModel * vec4(aPosition, 1.0);
            vPosM = pm.xyz;
            vNormalM = uNormalMatrix * aNormal;
            vUv = aUv;
            gl_Position = uViewProj * pm;
        }
        """;

    public const string ObjectFragment = "#version 330 core\n" + Common + """
        in vec3 vPosM;
        in vec3 vNormalM;
        in vec2 vUv;
        uniform sampler2D uEnv;       // equirect radiance in M, row 0 = zenith, mip-mapped
        uniform float uEnvLevels;     // number of mip levels - 1
        uniform float uEnvWidth;
        uniform sampler2D uDecal;
        uniform bool uHasDecal;
        uniform int uDecalBlend;      // 0 multiply, 1 mix by alpha
        uniform int uMode;            // bits: 1 diffuse, 2 mirror, 4 glossy, 8 GGX
        uniform vec3 uAlbedo;
        uniform vec3 uReflectance;
        uniform float uShininess;
        uniform float uRoughness;
        uniform float uMetallic;
        uniform vec3 uCameraPosM;
        uniform bool uApplyFilm;
        uniform float uExposure;
        uniform int uLighting;        // 0 image-based, 1 sphere map, 2 Blinn-Phong
        uniform sampler2D uSphereMirror;  // view-space sphere maps (paper section 4)
        uniform sampler2D uSphereDiffuse;
        uniform mat3 uMToCam;             // R
        out vec4 fragColor;

        vec2 equirect(vec3 d) {
            return vec2(fract(atan(d.y, d.x) / (2.0 * PI)), acos(clamp(d.z, -1.0, 1.0)) / PI);
        }

        // Equirect lookup of direction d (in M), filtered to the pixel's footprint.
        // atan() jumps from 1 to 0 at phi = 0, which would make the screen-space derivatives, and
        // so the mip level, explode along the seam: take the derivatives of whichever of u and
        // u+0.5 is continuous here. Near the poles a texel in u spans only sin(theta) of its
        // width in angle, so scale du by sin(theta) to keep the footprint's true angular size.
        vec3 environment(vec3 d) {
            vec2 uv = equirect(d);
            float sinTheta = sqrt(max(1.0 - d.z * d.z, 0.0));
            float u2 = fract(uv.x + 0.5);
            float dux = dFdx(uv.x), duy = dFdy(uv.x);
            float du2x = dFdx(u2), du2y = dFdy(u2);
            if (abs(du2x) < abs(dux)) dux = du2x;
            if (abs(du2y) < abs(duy)) duy = du2y;
            return textureGrad(uEnv, uv, vec2(dux * sinTheta, dFdx(uv.y)), vec2(duy * sinTheta, dFdy(uv.y))).rgb;
        }

        // Blurred lookup for a lobe of angular radius sigma (radians): the mip level whose texel spans
        // sigma. A box-filtered equirect pyramid stands in for a true spherical convolution.
        vec3 environmentLobe(vec3 d, float sigma) {
            float level = clamp(log2(max(sigma * uEnvWidth / (2.0 * PI), 1.0)), 0.0, uEnvLevels);
            return textureLod(uEnv, equirect(d), level).rgb;
        }

        // The native GGX split-sum chain (one equirect texture per roughness, increasing): linear in
        // roughness between levels, from the mirror lookup (roughness 0) up to the first. Without a
        // chain (uGgxCount 0), the old stand-in: a mip of the map whose texel spans the lobe.
        uniform sampler2D uGgx0, uGgx1, uGgx2, uGgx3, uGgx4, uGgx5;
        uniform int uGgxCount;
        uniform float uGgxRoughness[6];
        vec3 ggxLevel(int i, vec2 uv) {
            if (i == 0) return textureLod(uGgx0, uv, 0.0).rgb;
            if (i == 1) return textureLod(uGgx1, uv, 0.0).rgb;
            if (i == 2) return textureLod(uGgx2, uv, 0.0).rgb;
            if (i == 3) return textureLod(uGgx3, uv, 0.0).rgb;
            if (i == 4) return textureLod(uGgx4, uv, 0.0).rgb;
            return textureLod(uGgx5, uv, 0.0).rgb;
        }
        vec3 prefiltered(vec3 r, float rough, vec3 mirrorEnv) {
            if (uGgxCount == 0) return environmentLobe(r, rough * rough * 1.2);
            vec2 uv = equirect(r);
            if (rough <= uGgxRoughness[0]) return mix(mirrorEnv, ggxLevel(0, uv), rough / uGgxRoughness[0]);
            for (int i = 1; i < uGgxCount; ++i)
                if (rough <= uGgxRoughness[i]) {
                    float t = (rough - uGgxRoughness[i - 1]) / (uGgxRoughness[i] - uGgxRoughness[i - 1]);
                    return mix(ggxLevel(i - 1, uv), ggxLevel(i, uv), t);
                }
            return ggxLevel(uGgxCount - 1, uv);
        }

        // Sphere map lookup (OpenCV camera frame, the ball seen along +z): texel of unit normal m.
        vec3 sphereMap(sampler2D map, vec3 m) { return texture(map, vec2(0.5 + 0.5 * m.x, 0.5 + 0.5 * m.y)).rgb; }

        """ + ShaderMaths.SplitSumBrdf + """

        void main() {
            vec3 n = normalize(vNormalM);
            vec3 view = normalize(vPosM - uCameraPosM);
            if (dot(n, view) > 0.0) n = -n; // back faces of open meshes
            vec3 r = reflect(view, n);
            // The lookup is outside the branches: derivatives need uniform control flow.
            vec3 mirrorEnv = environment(r);

            vec3 e, mirror;
            if (uLighting == 1) {
                vec3 nc = uMToCam * n, rc = uMToCam * r;
                mirror = sphereMap(uSphereMirror, normalize(rc + vec3(0.0, 0.0, -1.0)));
                e = PI * sphereMap(uSphereDiffuse, nc); // the diffuse map stores E / pi
            } else if (uLighting == 2) {
                e = PI * 0.282095 * uSh[0];
                for (int i = 0; i < uLightCount; ++i) e += uLightIrr[i] * max(dot(n, uLightDir[i]), 0.0);
                mirror = vec3(0.0);
            } else {
                e = irradiance(n);
                mirror = mirrorEnv;
            }
            computeVisibility(vPosM, n);
            vec3 eShadow = shadowedIrradiance(n, e);

            vec3 albedo = uAlbedo;
            vec4 decal = uHasDecal ? texture(uDecal, vUv) : vec4(1.0);
            if (uHasDecal && uDecalBlend == 0) albedo *= decal.rgb;

            vec3 radiance = vec3(0.0);
            if ((uMode & 1) != 0) radiance += albedo / PI * eShadow;
            if (uLighting == 2) {
                if ((uMode & 8) != 0) radiance += (1.0 - uMetallic) * uAlbedo / PI * eShadow;
                // Blinn-Phong highlights of the lights (normalised lobe), shadowed.
                float s = (uMode & 2) != 0 ? 2000.0 : uShininess;
                vec3 ks = (uMode & 8) != 0 ? mix(vec3(0.04), uAlbedo, uMetallic) : uReflectance;
                if ((uMode & 14) != 0)
                    for (int i = 0; i < uLightCount; ++i) {
                        vec3 h = normalize(gDir[i] - view);
                        float c = max(dot(n, gDir[i]), 0.0);
                        radiance += ks * (s + 8.0) / (8.0 * PI) * pow(max(dot(n, h), 0.0), s) * c
                                  * uLightIrr[i] * gVis[i] * gFall[i];
                    }
            } else {
                if ((uMode & 2) != 0) radiance += uReflectance * mirror;
                if ((uMode & 4) != 0) // Phong cos^s lobe: angular std ~ sqrt(2 / (s + 2))
                    radiance += uReflectance * environmentLobe(r, sqrt(2.0 / (uShininess + 2.0)));
                if ((uMode & 8) != 0) {
                    float rough = clamp(uRoughness, 0.02, 1.0);
                    float nv = max(dot(n, -view), 1e-3);
                    vec3 f0 = mix(vec3(0.04), uAlbedo, uMetallic);
                    vec2 ab = envBrdf(nv, rough);
                    vec3 spec = prefiltered(r, rough, mirrorEnv) * (f0 * ab.x + ab.y);
                    radiance += (1.0 - uMetallic) * (1.0 - f0) * uAlbedo / PI * eShadow + spec;
                }
            }
            if (uHasDecal && uDecalBlend == 1)
                radiance = mix(radiance, decal.rgb / PI * eShadow, decal.a);

            if (!uApplyFilm) { fragColor = vec4(radiance, 1.0); return; }
            fragColor = vec4(encode(radiance * uExposure), 1.0);
        }
        """;

    // Depth only, from the light: the casters are the virtual objects.
    public const string DepthVertex = """
        #version 330 core
        layout(location = 0) in vec3 aPosition;
        uniform mat4 uModel;
        uniform mat4 uLightMatrix;
        void main() { gl_Position = uLightMatrix * uModel * vec4(aPosition, 1.0); }
        """;

    public const string DepthFragment = """
        #version 330 core
        void main() { }
        """;
}
