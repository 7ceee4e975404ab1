using System.Numerics;

namespace ProbeTool.Rendering;

/// <summary>
/// The split-sum environment BRDF of GGX (Karis 2013): for each (n.v, roughness) the scale A and bias B
/// of F0 in the integral of the specular lobe against a white environment, by importance sampling
/// (Hammersley points, GGX normal distribution, Smith-Schlick G with k = alpha / 2, Schlick Fresnel).
/// </summary>
public static class Dfg
{
    /// <summary>Table edge: Size x Size (n.v, roughness) cells.</summary>
    public const int Size = 32;
    private const int Samples = 128;

    /// <summary>Size x Size RG pairs, row = roughness, column = n.v, at texel centres (i + 0.5) / Size.</summary>
    public static readonly float[] Table = Build();

    private static float[] Build()
    {
        var table = new float[Size * Size * 2];
        for (int row = 0; row < Size; row++)
            for (int col = 0; col < Size; col++)
            {
                double nv = (col + 0.5) / Size, roughness = (row + 0.5) / Size;
                double alpha = roughness * roughness, k = alpha / 2;
                var v = new Vector3((float)Math.Sqrt(1 - nv * nv), 0, (float)nv);
                double a = 0, b = 0;
                for (int i = 0; i < Samples; i++)
                {
                    double u1 = (i + 0.5) / Samples, u2 = RadicalInverse((uint)i);
                    double phi = 2 * Math.PI * u2;
                    double cosH = Math.Sqrt((1 - u1) / (1 + (alpha * alpha - 1) * u1)), sinH = Math.Sqrt(1 - cosH * cosH);
                    var h = new Vector3((float)(sinH * Math.Cos(phi)), (float)(sinH * Math.Sin(phi)), (float)cosH);
                    double vh = Vector3.Dot(v, h);
                    Vector3 l = 2 * (float)vh * h - v;
                    double nl = l.Z;
                    if (nl <= 0 || vh <= 0) continue;
                    double g = nl / (nl * (1 - k) + k) * (nv / (nv * (1 - k) + k));
                    double gVis = g * vh / (cosH * nv);
                    double fc = Math.Pow(1 - vh, 5);
                    a += (1 - fc) * gVis;
                    b += fc * gVis;
                }
                table[2 * (row * Size + col)] = (float)(a / Samples);
                table[2 * (row * Size + col) + 1] = (float)(b / Samples);
            }
        return table;
    }

    private static double RadicalInverse(uint bits)
    {
        bits = (bits << 16) | (bits >> 16);
        bits = ((bits & 0x55555555u) << 1) | ((bits & 0xAAAAAAAAu) >> 1);
        bits = ((bits & 0x33333333u) << 2) | ((bits & 0xCCCCCCCCu) >> 2);
        bits = ((bits & 0x0F0F0F0Fu) << 4) | ((bits & 0xF0F0F0F0u) >> 4);
        bits = ((bits & 0x00FF00FFu) << 8) | ((bits & 0xFF00FF00u) >> 8);
        return bits * 2.3283064365386963e-10;
    }
}
