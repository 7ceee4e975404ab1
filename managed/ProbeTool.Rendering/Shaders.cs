namespace ProbeTool.Rendering;

/// <summary>GLSL 330 core sources. Frames: "M" = marker frame (world), see DESIGN.md.</summary>
internal static class Shaders
{
    // Full-screen triangle from gl_VertexID; needs no vertex buffer.
    public const string BackgroundVertex = """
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
        uniform vec2 uViewport;
        out vec4 fragColor;
        void main() {
            vec2 uv = vec2(gl_FragCoord.x / uViewport.x, 1.0 - gl_FragCoord.y / uViewport.y);
            fragColor = vec4(texture(uBackground, uv).rgb, 1.0);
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

    public const string ObjectFragment = """
        #version 330 core
        in vec3 vPosM;
        in vec3 vNormalM;
        in vec2 vUv;
        uniform vec3 uSh[9];          // radiance SH9, RGB, in M
        uniform sampler2D uEnv;       // equirect radiance in M, row 0 = zenith
        uniform sampler2D uDecal;
        uniform bool uHasDecal;
        uniform int uMode;            // bit 0 diffuse, bit 1 mirror
        uniform vec3 uAlbedo;
        uniform vec3 uReflectance;
        uniform vec3 uCameraPosM;
        uniform bool uApplyFilm;
        uniform float uExposure;
        uniform int uResponse;        // 0 linear, 1 sRGB, 2 gamma
        uniform float uInvGamma;
        out vec4 fragColor;

        const float PI = 3.14159265358979;

        // Ramamoorthi & Hanrahan: E(n) = sum_l A_l sum_m L_lm Y_lm(n).
        vec3 irradiance(vec3 n) {
            const float A0 = PI, A1 = 2.0 * PI / 3.0, A2 = PI / 4.0;
            vec3 e = A0 * 0.282095 * uSh[0];
            e += A1 * 0.488603 * (n.y * uSh[1] + n.z * uSh[2] + n.x * uSh[3]);
            e += A2 * (1.092548 * (n.x * n.y * uSh[4] + n.y * n.z * uSh[5] + n.x * n.z * uSh[7])
                     + 0.315392 * (3.0 * n.z * n.z - 1.0) * uSh[6]
                     + 0.546274 * (n.x * n.x - n.y * n.y) * uSh[8]);
            return max(e, vec3(0.0)); // SH ringing can go negative; light cannot
        }

        // Equirect lookup of direction d (in M), filtered to the pixel's footprint.
        // atan() jumps from 1 to 0 at phi = 0, which would make the screen-space derivatives, and
        // so the mip level, explode along the seam: take the derivatives of whichever of u and
        // u+0.5 is continuous here. Near the poles a texel in u spans only sin(theta) of its
        // width in angle, so scale du by sin(theta) to keep the footprint's true angular size
        // (else the poles blur to the map's average).
        vec3 environment(vec3 d) {
            float u = fract(atan(d.y, d.x) / (2.0 * PI));
            float cosTheta = clamp(d.z, -1.0, 1.0);
            float v = acos(cosTheta) / PI;
            float sinTheta = sqrt(max(1.0 - cosTheta * cosTheta, 0.0));
            float u2 = fract(u + 0.5);
            float dux = dFdx(u), duy = dFdy(u);
            float du2x = dFdx(u2), du2y = dFdy(u2);
            if (abs(du2x) < abs(dux)) dux = du2x;
            if (abs(du2y) < abs(duy)) duy = du2y;
            dux *= sinTheta;
            duy *= sinTheta;
            return textureGrad(uEnv, vec2(u, v), vec2(dux, dFdx(v)), vec2(duy, dFdy(v))).rgb;
        }

        vec3 srgbEncode(vec3 x) {
            return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), x));
        }

        void main() {
            vec3 n = normalize(vNormalM);
            vec3 view = normalize(vPosM - uCameraPosM);
            vec3 radiance = vec3(0.0);
            // The lookup is outside the branch: derivatives need uniform control flow.
            vec3 reflected = environment(reflect(view, n));
            if ((uMode & 1) != 0) {
                vec3 albedo = uAlbedo;
                if (uHasDecal) albedo *= texture(uDecal, vUv).rgb;
                radiance += albedo / PI * irradiance(n);
            }
            if ((uMode & 2) != 0) radiance += uReflectance * reflected;

            if (!uApplyFilm) { fragColor = vec4(radiance, 1.0); return; }
            vec3 x = clamp(radiance * uExposure, 0.0, 1.0);
            if (uResponse == 1) x = srgbEncode(x);
            else if (uResponse == 2) x = pow(x, vec3(uInvGamma));
            fragColor = vec4(x, 1.0);
        }
        """;
}
