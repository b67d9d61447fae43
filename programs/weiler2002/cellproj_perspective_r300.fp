!!ARBfp1.0
# The fragment stage of the perspective cell projection (NOT from the slides: derived for
# celproj, issue 16), for ARB_fragment_program hardware (Radeon 9700 / R300 class), with the
# vertex program cellproj_perspective.vp and the RGBA8 pre-integration table of the
# orthographic paths on texture unit 0. Derivation: docs/cell_projection.md, "Perspective".
#
# Inputs (perspective-correctly interpolated):
#   texcoord[0].xyz = rho_0, rho_1, rho_2 (routed; the invalid value for faces turned to the
#                     eye), texcoord[0].w = 1
#   texcoord[1].x   = g.(x - E), texcoord[1].z = s (mapped scalar at the entry point)
#   texcoord[2].z   = s
#   texcoord[3].xyz = x - E
# env[0] = (1/D, 1 - 2^-12, 0, 1): the table's length range D and the largest m taken.
# The exit: m = min(rho) in [0, 1), u = m / (1 - m), l = u |x - E|, s_back = s + u g.(x - E);
# the table at (s_back, s_front, l / D), texel centres on the nodes as for the other paths.
PARAM k = program.env[0];
TEMP m, d, c;
MIN m.x, fragment.texcoord[0].x, fragment.texcoord[0].y;
MIN m.x, m.x, fragment.texcoord[0].z;
MAX m.x, m.x, k.z;
MIN m.x, m.x, k.y;
SUB d.x, k.w, m.x;
RCP d.x, d.x;
MUL m.y, m.x, d.x;                                  # u = m / (1 - m)
DP3 d.y, fragment.texcoord[3], fragment.texcoord[3];
RSQ d.z, d.y;
MUL d.w, d.y, d.z;                                  # |x - E|
MUL d.w, d.w, m.y;                                  # l = u |x - E|
MUL c.z, d.w, k.x;                                  # l / D
MAD c.x, m.y, fragment.texcoord[1].x, fragment.texcoord[1].z;    # s_back
MOV c.y, fragment.texcoord[2].z;                    # s_front
TEX result.color, c, texture[0], 3D;
END
