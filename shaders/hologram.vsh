// Hologram vertex shader (Dan Evans 2003): passes the card's uv and the view-dependent
// dot product DP that the pixel shader (hologram.psh) turns into a frame of the atlas.
//
// Contract
//   v0     position (object space)
//   v1     the surface tangent T, stored in the normal as the seed does (unit length, in the
//          card's plane, pointing along +u)
//   v2     texture coordinate uv
//   c0-c3  world-view-projection: oPos.i = dot(v0, c_i) (rows of the matrix)
//   c4     the eye position in object space
//   oPos   clip-space position
//   oT0.xy uv
//   oT1.x  DP = 1/2 * (normalize(eye - pos) . T) + 1/2, in [0, 1]
vs_2_0
def c5, 0.5, 0, 0, 0
dcl_position v0
dcl_normal v1
dcl_texcoord v2

m4x4 oPos, v0, c0
mov oT0.xy, v2
// the direction to the eye, normalised
sub r0.xyz, c4, v0
dp3 r0.w, r0, r0
rsq r0.w, r0.w
mul r0.xyz, r0, r0.w
// Eye . T, scaled and biased from [-1, 1] to [0, 1]
dp3 r1.x, r0, v1
mad oT1.x, r1.x, c5.x, c5.x
