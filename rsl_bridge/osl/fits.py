"""Fitted Cycles closure parameters for physical mode (written by scripts/fit_closures.py;
do not edit by hand: run the script again).

For each RSL roughness ``roughness[i]``: the Cycles closure parameter ``parameter[i]``
and weight ``weight[i]`` whose render is closest (least squares) to the reference
evaluator's picture of the RSL function on the fit's pictures (the sphere, 96x96, two
point lights in turn). Tables:
- ``specular_beckmann`` (what osl/physical.py uses for RSL specular()): Beckmann alpha,
  the weight times the view factor N.V / G1(V) of physical.VIEW_FACTOR;
- ``specular`` (kept for the record: GGX alpha, weight times GGX's N.V / G1(V)); it
  leaves about twice the Beckmann fit's error (GGX's long tails);
- ``oren_nayar``: Cycles' oren_nayar sigma and weight for the seed's Oren-Nayar.
``rmse`` is the remaining error there, ``rmse_before`` the error of the mapping used
before the fit (specular: GGX, alpha = sqrt(2/(n+2)), weight 4 alpha^2, n = 1/roughness,
no view factor; Oren-Nayar: sigma = roughness, weight 1), ``peak`` the brightest target
pixel. ``osl/physical.py`` interpolates these tables linearly in the roughness (clamped
to their ends).
"""

FITS = {
    "specular": {
        "roughness": [
            0.02,
            0.05,
            0.1,
            0.2,
            0.35,
            0.5,
            0.75,
            1.0
        ],
        "parameter": [
            0.208743,
            0.318668,
            0.425066,
            0.546266,
            0.650795,
            0.714281,
            0.786992,
            0.830121
        ],
        "weight": [
            0.200208,
            0.477465,
            0.877737,
            1.498534,
            2.160393,
            2.620862,
            3.17542,
            3.53242
        ],
        "rmse": [
            0.013463,
            0.021998,
            0.039734,
            0.068755,
            0.096684,
            0.11499,
            0.133802,
            0.148702
        ],
        "rmse_before": [
            0.044717,
            0.069346,
            0.093062,
            0.120822,
            0.14418,
            0.158731,
            0.174685,
            0.185426
        ],
        "peak": [
            2.355346,
            2.369556,
            2.374312,
            2.383569,
            2.406828,
            2.420089,
            2.44885,
            2.46998
        ]
    },
    "specular_beckmann": {
        "roughness": [
            0.02,
            0.05,
            0.1,
            0.2,
            0.35,
            0.5,
            0.75,
            1.0
        ],
        "parameter": [
            0.196531,
            0.3083,
            0.416116,
            0.545199,
            0.656092,
            0.720218,
            0.796076,
            0.844675
        ],
        "weight": [
            0.152323,
            0.36391,
            0.662335,
            1.135663,
            1.632763,
            1.961999,
            2.357079,
            2.6198
        ],
        "rmse": [
            0.006318,
            0.00564,
            0.018901,
            0.046761,
            0.077575,
            0.101228,
            0.125136,
            0.14349
        ],
        "rmse_before": [
            0.044717,
            0.069346,
            0.093062,
            0.120822,
            0.14418,
            0.158731,
            0.174685,
            0.185426
        ],
        "peak": [
            2.355346,
            2.369556,
            2.374312,
            2.383569,
            2.406828,
            2.420089,
            2.44885,
            2.46998
        ]
    },
    "oren_nayar": {
        "roughness": [
            0.0,
            0.25,
            0.5,
            0.75,
            1.0
        ],
        "parameter": [
            0.0,
            0.077624,
            0.160156,
            0.212948,
            0.247332
        ],
        "weight": [
            0.999999,
            0.953944,
            0.844786,
            0.755581,
            0.69937
        ],
        "rmse": [
            1e-06,
            0.010099,
            0.01743,
            0.020432,
            0.02171
        ],
        "rmse_before": [
            1e-06,
            0.025115,
            0.057449,
            0.087139,
            0.109746
        ],
        "peak": [
            2.395363,
            2.20465,
            1.879121,
            1.640522,
            1.494851
        ]
    }
}
