/* numtext.c -- rows of doubles as CSV text that reads back to the same doubles, bit for bit.
 *
 * A value with the same bits as the one above it in the previous row (a constant channel, a held
 * segment: a quarter of a typical result) is not formatted again: its text is copied from there.
 * A column alone (kc_format_column, XML) copies a value's text from the value before it.
 *
 * The CSV result writer (kcengine/results/formats/csv.py) turns ~10^6 doubles a test into text;
 * np.savetxt("%.17g") takes ~1 us a value, this some nanoseconds. The text of x is Python's
 * repr(x): the shortest decimal that reads back to x (round half to even, as strtod, Python's float
 * and numpy read), of those the nearest to x, a tie to the even digit, in repr's layout (fixed for
 * decimal exponents -4 .. 15, else d.ddde+XX), except that an integral value has no ".0": "1", "0",
 * "-0", "1e+16"; nan, inf, -inf as such (a NaN's sign and payload are not written).
 *
 * The digits come from Schubfach (R. Giulietti, "The Schubfach way to render doubles", 2020; the
 * algorithm of Java's Double.toString since JDK 19), straight from the binary significand c and
 * exponent q of x = c 2^q: with k = floor(log10 of the rounding interval's width), the interval's
 * ends and x are scaled by 10^-k through one 126-bit upper approximation g of 10^-k (table G, from
 * tools/numtext_table.py) and three 64 x 128-bit products whose dropped bits are kept as a sticky
 * bit, so that comparing a decimal with an end is exact; then the interval holds a multiple of
 * 10^(k+1) (at most one: the shortest) or else one or both of floor(x 10^-k) and the next integer
 * (the nearer, ties even), chosen by arithmetic rather than branches. Java keeps two digits at
 * least; here one is enough (5e-324, as repr). The digits are made sixteen at a time in SSE2
 * registers (digits16; eight at a time in a word without SSE2, digit_word) and the text is stored
 * from registers in pieces of fixed sizes; no snprintf anywhere. On test 4.1's table (10^6 values)
 * this is ~20 ns a value with the copies, 1.7 times the speed of the 15/16/17-digit scheme before.
 *
 * Needs gcc or clang (unsigned __int128, arithmetic right shift of negative integers).
 */
#include <stdint.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define KC_NUMTEXT_ABI 3
#define KC_NUMTEXT_MAX 32 /* bytes a value may take, separator included (at most 24 and one) */

#define K_MIN (-324)
#define K_MAX 292
#define Q_MIN (-1074)
#define C_MIN (UINT64_C(1) << 52)
#define C_TINY 3 /* subnormal significands below this are scaled by 10 first (the paper's c_tiny) */
#define MASK63 ((UINT64_C(1) << 63) - 1)

__extension__ typedef unsigned __int128 u128;

/* The steps of one value, inlined into its loop (gcc would call the larger ones). */
#define STEP static inline __attribute__((always_inline))

/* BEGIN numtext_table.py */
static const uint64_t G[617][2] = { /* g1, g0 of 10^-k, k = -324.. */
    {UINT64_C(0x4f0cedc95a718dd4), UINT64_C(0x5b01e8b09aa0d1b5)}, /* 10^324 */
    {UINT64_C(0x7e7b160ef71c1621), UINT64_C(0x119ca780f767b5ee)}, /* 10^323 */
    {UINT64_C(0x652f44d8c5b011b4), UINT64_C(0x0e16ec672c52f7f2)}, /* 10^322 */
    {UINT64_C(0x50f29d7a37c00e29), UINT64_C(0x581256b8f0425ff5)}, /* 10^321 */
    {UINT64_C(0x40c21794f96671ba), UINT64_C(0x79a84560c0351991)}, /* 10^320 */
    {UINT64_C(0x679cf287f570b5f7), UINT64_C(0x75da089acd21c281)}, /* 10^319 */
    {UINT64_C(0x52e3f5399126f7f9), UINT64_C(0x44ae6d48a41b0201)}, /* 10^318 */
    {UINT64_C(0x424ff76140ebf994), UINT64_C(0x36f1f106e9af34cd)}, /* 10^317 */
    {UINT64_C(0x6a198bcece465c20), UINT64_C(0x57e981a4a918547b)}, /* 10^316 */
    {UINT64_C(0x54e13ca571d1e34d), UINT64_C(0x2cbace1d541376c9)}, /* 10^315 */
    {UINT64_C(0x43e763b78e4182a4), UINT64_C(0x23c8a4e44342c56e)}, /* 10^314 */
    {UINT64_C(0x6ca56c58e39c043a), UINT64_C(0x060dd4a06b9e08b0)}, /* 10^313 */
    {UINT64_C(0x56eabd13e9499cfb), UINT64_C(0x1e7176e6bc7e6d59)}, /* 10^312 */
    {UINT64_C(0x458897432107b0c8), UINT64_C(0x7ec12bebc9febde1)}, /* 10^311 */
    {UINT64_C(0x6f40f20501a5e7a7), UINT64_C(0x7e01dfdfa9979635)}, /* 10^310 */
    {UINT64_C(0x5900c19d9aeb1fb9), UINT64_C(0x4b34b319547944f7)}, /* 10^309 */
    {UINT64_C(0x4733ce17af227fc7), UINT64_C(0x55c3c27aa9fa9d93)}, /* 10^308 */
    {UINT64_C(0x71ec7cf2b1d0cc72), UINT64_C(0x560603f7765dc8ea)}, /* 10^307 */
    {UINT64_C(0x5b2397288e40a38e), UINT64_C(0x7804cff92b7e3a55)}, /* 10^306 */
    {UINT64_C(0x48e945ba0b66e93f), UINT64_C(0x13370cc755fe9511)}, /* 10^305 */
    {UINT64_C(0x74a86f90123e41fe), UINT64_C(0x51f1ae0bbcca881b)}, /* 10^304 */
    {UINT64_C(0x5d538c7341cb67fe), UINT64_C(0x74c1580963d539af)}, /* 10^303 */
    {UINT64_C(0x4aa93d29016f8665), UINT64_C(0x43cde0078310faf3)}, /* 10^302 */
    {UINT64_C(0x77752ea8024c0a3c), UINT64_C(0x0616333f381b2b1e)}, /* 10^301 */
    {UINT64_C(0x5f90f22001d66e96), UINT64_C(0x3811c298f9af55b1)}, /* 10^300 */
    {UINT64_C(0x4c73f4e667debede), UINT64_C(0x600e35472e25de28)}, /* 10^299 */
    {UINT64_C(0x7a532170a6313164), UINT64_C(0x3349eed849d6303f)}, /* 10^298 */
    {UINT64_C(0x61dc1ac084f42783), UINT64_C(0x42a18be03b11c033)}, /* 10^297 */
    {UINT64_C(0x4e49af006a5cec69), UINT64_C(0x1bb46fe695a7ccf5)}, /* 10^296 */
    {UINT64_C(0x7d42b19a43c7e0a8), UINT64_C(0x2c53e63dbc3fae55)}, /* 10^295 */
    {UINT64_C(0x64355ae1cfd31a20), UINT64_C(0x237651cafcffbeaa)}, /* 10^294 */
    {UINT64_C(0x502aaf1b0ca8e1b3), UINT64_C(0x35f8416f30cc9888)}, /* 10^293 */
    {UINT64_C(0x402225af3d53e7c2), UINT64_C(0x5e603458f3d6e06d)}, /* 10^292 */
    {UINT64_C(0x669d0918621fd937), UINT64_C(0x4a3386f4b957cd7b)}, /* 10^291 */
    {UINT64_C(0x52173a79e8197a92), UINT64_C(0x6e8f9f2a2ddfd796)}, /* 10^290 */
    {UINT64_C(0x41ac2ec7ece12edb), UINT64_C(0x720c7f54f17fdfab)}, /* 10^289 */
    {UINT64_C(0x69137e0cae3517c6), UINT64_C(0x1ce0cbbb1bffcc45)}, /* 10^288 */
    {UINT64_C(0x540f980a24f74638), UINT64_C(0x171a3c95afffd69e)}, /* 10^287 */
    {UINT64_C(0x433facd4ea5f6b60), UINT64_C(0x127b63aaf3331218)}, /* 10^286 */
    {UINT64_C(0x6b991487dd657899), UINT64_C(0x6a5f05de51eb5026)}, /* 10^285 */
    {UINT64_C(0x5614106cb11dfa14), UINT64_C(0x5518d17ea7ef7352)}, /* 10^284 */
    {UINT64_C(0x44dcd9f08db194dd), UINT64_C(0x2a7a41321ff2c2a8)}, /* 10^283 */
    {UINT64_C(0x6e2e2980e2b5bafb), UINT64_C(0x5d906850331e043f)}, /* 10^282 */
    {UINT64_C(0x5824ee00b55e2f2f), UINT64_C(0x647386a68f4b3699)}, /* 10^281 */
    {UINT64_C(0x4683f19a2ab1bf59), UINT64_C(0x36c2d21ed908f87b)}, /* 10^280 */
    {UINT64_C(0x70d31c29dde93228), UINT64_C(0x579e1cfe280e5a5d)}, /* 10^279 */
    {UINT64_C(0x5a427cee4b20f4ed), UINT64_C(0x2c7e7d98200b7b7e)}, /* 10^278 */
    {UINT64_C(0x483530bea280c3f1), UINT64_C(0x09fecae019a2c932)}, /* 10^277 */
    {UINT64_C(0x73884dfdd0ce064e), UINT64_C(0x43314499c29e0eb6)}, /* 10^276 */
    {UINT64_C(0x5c6d0b3173d8050b), UINT64_C(0x4f5a9d47cee4d891)}, /* 10^275 */
    {UINT64_C(0x49f0d5c129799da2), UINT64_C(0x72aee4397250ad41)}, /* 10^274 */
    {UINT64_C(0x764e22cea8c295d1), UINT64_C(0x377e39f583b44868)}, /* 10^273 */
    {UINT64_C(0x5ea4e8a553cede41), UINT64_C(0x12cb61913629d387)}, /* 10^272 */
    {UINT64_C(0x4bb72084430be500), UINT64_C(0x756f8140f8217605)}, /* 10^271 */
    {UINT64_C(0x792500d39e796e67), UINT64_C(0x6f18cece59cf233c)}, /* 10^270 */
    {UINT64_C(0x60ea670fb1fabeb9), UINT64_C(0x3f470bd847d8e8fd)}, /* 10^269 */
    {UINT64_C(0x4d885272f4c89894), UINT64_C(0x329f3cad064720ca)}, /* 10^268 */
    {UINT64_C(0x7c0d50b7ee0dc0ed), UINT64_C(0x37652de1a3a50143)}, /* 10^267 */
    {UINT64_C(0x633dda2cbe716724), UINT64_C(0x2c50f1814fb73436)}, /* 10^266 */
    {UINT64_C(0x4f64ae8a31f45283), UINT64_C(0x3d0d8e010c92902b)}, /* 10^265 */
    {UINT64_C(0x7f077da9e986ea6b), UINT64_C(0x7b48e334e0ea8045)}, /* 10^264 */
    {UINT64_C(0x659f97bb2138bb89), UINT64_C(0x49071c2a4d88669d)}, /* 10^263 */
    {UINT64_C(0x514c796280fa2fa1), UINT64_C(0x20d27ceea46d1ee4)}, /* 10^262 */
    {UINT64_C(0x4109fab533fb594d), UINT64_C(0x670eca58838a7f1d)}, /* 10^261 */
    {UINT64_C(0x680ff788532bc216), UINT64_C(0x0b4add5a6c10cb62)}, /* 10^260 */
    {UINT64_C(0x533ff939dc2301ab), UINT64_C(0x22a24aaebcda3c4e)}, /* 10^259 */
    {UINT64_C(0x4299942e49b59aef), UINT64_C(0x354ea22563e1c9d8)}, /* 10^258 */
    {UINT64_C(0x6a8f537d42bc2b18), UINT64_C(0x554a9d089fcfa95a)}, /* 10^257 */
    {UINT64_C(0x553f75fdcefcef46), UINT64_C(0x776ee406e63fbaae)}, /* 10^256 */
    {UINT64_C(0x4432c4cb0bfd8c38), UINT64_C(0x5f8be99f1e996225)}, /* 10^255 */
    {UINT64_C(0x6d1e07ab466279f4), UINT64_C(0x327975cb64289d08)}, /* 10^254 */
    {UINT64_C(0x574b3955d1e86190), UINT64_C(0x28612b091ced4a6d)}, /* 10^253 */
    {UINT64_C(0x45d5c777db204e0d), UINT64_C(0x06b4226db0bdd524)}, /* 10^252 */
    {UINT64_C(0x6fbc72595e9a167b), UINT64_C(0x24536a491ac95506)}, /* 10^251 */
    {UINT64_C(0x59638eade54811fc), UINT64_C(0x1d0f883a7bd44405)}, /* 10^250 */
    {UINT64_C(0x4782d88b1dd34196), UINT64_C(0x4a72d361fca9d004)}, /* 10^249 */
    {UINT64_C(0x726af411c952028a), UINT64_C(0x43eaebcffaa94cd3)}, /* 10^248 */
    {UINT64_C(0x5b88c3416ddb353b), UINT64_C(0x4fef230cc88770a9)}, /* 10^247 */
    {UINT64_C(0x493a35cdf17c2a96), UINT64_C(0x0cbf4f3d6d3926ee)}, /* 10^246 */
    {UINT64_C(0x7529efafe8c6aa89), UINT64_C(0x61321862485b717c)}, /* 10^245 */
    {UINT64_C(0x5dbb262653d22207), UINT64_C(0x675b46b506af8dfd)}, /* 10^244 */
    {UINT64_C(0x4afc1e850fdb4e6c), UINT64_C(0x52af6bc405593e64)}, /* 10^243 */
    {UINT64_C(0x77f9ca6e7fc54a47), UINT64_C(0x377f12d33bc1fd6d)}, /* 10^242 */
    {UINT64_C(0x5ffb085866376e9f), UINT64_C(0x45ff42429634cabd)}, /* 10^241 */
    {UINT64_C(0x4cc8d379eb5f8bb2), UINT64_C(0x6b329b68782a3bcb)}, /* 10^240 */
    {UINT64_C(0x7adaebf64565ac51), UINT64_C(0x2b842bda59dd2c77)}, /* 10^239 */
    {UINT64_C(0x6248bcc5045156a7), UINT64_C(0x3c69bcaeae4a89f9)}, /* 10^238 */
    {UINT64_C(0x4ea0970403744552), UINT64_C(0x6387ca25583ba194)}, /* 10^237 */
    {UINT64_C(0x7dcdbe6cd253a21e), UINT64_C(0x05a6103bc05f68ed)}, /* 10^236 */
    {UINT64_C(0x64a498570ea94e7e), UINT64_C(0x37b80cfc99e5ed8a)}, /* 10^235 */
    {UINT64_C(0x5083ad1272210b98), UINT64_C(0x2c933d96e184be08)}, /* 10^234 */
    {UINT64_C(0x40695741f4e73c79), UINT64_C(0x7075cadf1ad09807)}, /* 10^233 */
    {UINT64_C(0x670ef2032171fa5c), UINT64_C(0x4d8944982ae759a4)}, /* 10^232 */
    {UINT64_C(0x52725b35b45b2eb0), UINT64_C(0x3e076a135585e150)}, /* 10^231 */
    {UINT64_C(0x41f515c49048f226), UINT64_C(0x64d2bb42aad1810d)}, /* 10^230 */
    {UINT64_C(0x698822d41a0e503e), UINT64_C(0x07b7920444826815)}, /* 10^229 */
    {UINT64_C(0x546ce8a9ae71d9cb), UINT64_C(0x1fc60e69d0685344)}, /* 10^228 */
    {UINT64_C(0x438a53baf1f4ae3c), UINT64_C(0x196b3ebb0d20429d)}, /* 10^227 */
    {UINT64_C(0x6c1085f7e9877d2d), UINT64_C(0x0f11fdf815006a94)}, /* 10^226 */
    {UINT64_C(0x56739e5fee05fdbd), UINT64_C(0x58db319344005543)}, /* 10^225 */
    {UINT64_C(0x45294b7ff19e6497), UINT64_C(0x60af5adc3666aa9c)}, /* 10^224 */
    {UINT64_C(0x6ea878ccb5ca3a8c), UINT64_C(0x344bc4938a3dddc7)}, /* 10^223 */
    {UINT64_C(0x5886c70a2b082ed6), UINT64_C(0x5d096a0fa1cb17d2)}, /* 10^222 */
    {UINT64_C(0x46d238d4ef39bf12), UINT64_C(0x173abb3fb4a27975)}, /* 10^221 */
    {UINT64_C(0x71505aee4b8f981d), UINT64_C(0x0b912b992103f588)}, /* 10^220 */
    {UINT64_C(0x5aa6af25093face4), UINT64_C(0x0940efadb4032ad3)}, /* 10^219 */
    {UINT64_C(0x488558ea6dcc8a50), UINT64_C(0x07672624900288a9)}, /* 10^218 */
    {UINT64_C(0x74088e43e2e0dd4c), UINT64_C(0x723ea36db337410e)}, /* 10^217 */
    {UINT64_C(0x5cd3a5031be71770), UINT64_C(0x5b654f8af5c5cda5)}, /* 10^216 */
    {UINT64_C(0x4a42ea68e31f45f3), UINT64_C(0x62b772d5916b0aeb)}, /* 10^215 */
    {UINT64_C(0x76d1770e38320986), UINT64_C(0x0458b7bc1bde77dd)}, /* 10^214 */
    {UINT64_C(0x5f0df8d82cf4d46b), UINT64_C(0x1d13c630164b9318)}, /* 10^213 */
    {UINT64_C(0x4c0b2d79bd90a9ef), UINT64_C(0x30dc9e8cdea2dc13)}, /* 10^212 */
    {UINT64_C(0x79ab7bf5fc1aa97f), UINT64_C(0x0160fdae31049351)}, /* 10^211 */
    {UINT64_C(0x6155fcc4c9aeedff), UINT64_C(0x1ab3fe24f403a90e)}, /* 10^210 */
    {UINT64_C(0x4dde63d0a158be65), UINT64_C(0x6229981d9002eda5)}, /* 10^209 */
    {UINT64_C(0x7c97061a9bc130a2), UINT64_C(0x69dc2695b337e2a1)}, /* 10^208 */
    {UINT64_C(0x63ac04e2163426e8), UINT64_C(0x54b01ede28f9821b)}, /* 10^207 */
    {UINT64_C(0x4fbcd0b4de901f20), UINT64_C(0x43c018b1ba6134e2)}, /* 10^206 */
    {UINT64_C(0x7f9481216419cb67), UINT64_C(0x1f99c11c5d68549d)}, /* 10^205 */
    {UINT64_C(0x6610674de9ae3c52), UINT64_C(0x4c7b00e37ded107e)}, /* 10^204 */
    {UINT64_C(0x51a6b90b21583042), UINT64_C(0x09fc00b5fe574065)}, /* 10^203 */
    {UINT64_C(0x41522da2811359ce), UINT64_C(0x3b3000919845cd1d)}, /* 10^202 */
    {UINT64_C(0x68837c3734ebc2e3), UINT64_C(0x784ccdb5c06fae95)}, /* 10^201 */
    {UINT64_C(0x539c635f5d8968b6), UINT64_C(0x2d0a3e2b00595877)}, /* 10^200 */
    {UINT64_C(0x42e382b2b13aba2b), UINT64_C(0x3da1cb5599e11393)}, /* 10^199 */
    {UINT64_C(0x6b059deab52ac378), UINT64_C(0x629c7888f634ec1e)}, /* 10^198 */
    {UINT64_C(0x559e17eef755692d), UINT64_C(0x3549fa072b5d89b1)}, /* 10^197 */
    {UINT64_C(0x447e798bf91120f1), UINT64_C(0x1107fb38ef7e07c1)}, /* 10^196 */
    {UINT64_C(0x6d9728dff4e834b5), UINT64_C(0x01a65ec17f300c68)}, /* 10^195 */
    {UINT64_C(0x57ac20b32a535d5d), UINT64_C(0x4e1eb23465c009ed)}, /* 10^194 */
    {UINT64_C(0x46234d5c21dc4ab1), UINT64_C(0x24e55b5d1e333b24)}, /* 10^193 */
    {UINT64_C(0x70387bc69c93aab5), UINT64_C(0x216ef894fd1ec506)}, /* 10^192 */
    {UINT64_C(0x59c6c96bb076222a), UINT64_C(0x4df2607730e56a6c)}, /* 10^191 */
    {UINT64_C(0x47d23abc8d2b4e88), UINT64_C(0x3e5b805f5a5121f0)}, /* 10^190 */
    {UINT64_C(0x72e9f79415121740), UINT64_C(0x63c59a322a1b697f)}, /* 10^189 */
    {UINT64_C(0x5bee5fa9aa74df67), UINT64_C(0x03047b5b54e2bacc)}, /* 10^188 */
    {UINT64_C(0x498b7fbaeec3e5ec), UINT64_C(0x0269fc4910b5623d)}, /* 10^187 */
    {UINT64_C(0x75abff917e063cac), UINT64_C(0x6a432d41b45569fb)}, /* 10^186 */
    {UINT64_C(0x5e2332dacb38308a), UINT64_C(0x21cf5767c37787fc)}, /* 10^185 */
    {UINT64_C(0x4b4f5be23c2cf3a1), UINT64_C(0x67d912b9692c6cca)}, /* 10^184 */
    {UINT64_C(0x787ef969f9e185cf), UINT64_C(0x595b5128a8471476)}, /* 10^183 */
    {UINT64_C(0x60659454c7e79e3f), UINT64_C(0x6115da86ed05a9f8)}, /* 10^182 */
    {UINT64_C(0x4d1e1043d31fb1cc), UINT64_C(0x4dab1538bd9e2193)}, /* 10^181 */
    {UINT64_C(0x7b634d3951cc4fad), UINT64_C(0x62ab552795c9cf52)}, /* 10^180 */
    {UINT64_C(0x62b5d7610e3d0c8b), UINT64_C(0x0222aa86116e3f75)}, /* 10^179 */
    {UINT64_C(0x4ef7df80d830d6d5), UINT64_C(0x4e822204dabe992a)}, /* 10^178 */
    {UINT64_C(0x7e59659af38157bc), UINT64_C(0x17369cd49130f510)}, /* 10^177 */
    {UINT64_C(0x65145148c2cddfc9), UINT64_C(0x5f5ee3dd40f3f740)}, /* 10^176 */
    {UINT64_C(0x50dd0dd3cf0b196e), UINT64_C(0x1918b64a9a5cc5cd)}, /* 10^175 */
    {UINT64_C(0x40b0d7dca5a27abe), UINT64_C(0x4746f83baeb09e3e)}, /* 10^174 */
    {UINT64_C(0x678159610903f797), UINT64_C(0x253e59f91780fd2f)}, /* 10^173 */
    {UINT64_C(0x52cde11a6d9cc612), UINT64_C(0x50feae60df9a6426)}, /* 10^172 */
    {UINT64_C(0x423e4daebe1704db), UINT64_C(0x5a65584d7faeb685)}, /* 10^171 */
    {UINT64_C(0x69fd4917968b3af9), UINT64_C(0x10a226e265e4573b)}, /* 10^170 */
    {UINT64_C(0x54caa0dfaba29594), UINT64_C(0x0d4e8581eb1d1295)}, /* 10^169 */
    {UINT64_C(0x43d54d7fbc821143), UINT64_C(0x243ed134bc174211)}, /* 10^168 */
    {UINT64_C(0x6c887bff94034ed2), UINT64_C(0x06cae85460253682)}, /* 10^167 */
    {UINT64_C(0x56d396661002a574), UINT64_C(0x6bd586a9e6842b9b)}, /* 10^166 */
    {UINT64_C(0x457611eb40021df7), UINT64_C(0x09779eee52035616)}, /* 10^165 */
    {UINT64_C(0x6f234fdeccd02ff1), UINT64_C(0x5bf297e3b66bbcef)}, /* 10^164 */
    {UINT64_C(0x58e90cb23d73598e), UINT64_C(0x165bacb62b8963f3)}, /* 10^163 */
    {UINT64_C(0x4720d6f4fdf5e13e), UINT64_C(0x451623c4efa11cc2)}, /* 10^162 */
    {UINT64_C(0x71ce24bb2fefceca), UINT64_C(0x3b569fa17f682e03)}, /* 10^161 */
    {UINT64_C(0x5b0b5095bff30bd5), UINT64_C(0x15dee61acc535803)}, /* 10^160 */
    {UINT64_C(0x48d5da11665c0977), UINT64_C(0x2b18b8157042accf)}, /* 10^159 */
    {UINT64_C(0x74895ce8a3c6758b), UINT64_C(0x5e8df355806aae18)}, /* 10^158 */
    {UINT64_C(0x5d3ab0ba1c9ec46f), UINT64_C(0x653e5c4466bbbe7a)}, /* 10^157 */
    {UINT64_C(0x4a955a2e7d4bd059), UINT64_C(0x3765169d1efc9861)}, /* 10^156 */
    {UINT64_C(0x77555d172edfb3c2), UINT64_C(0x256e8a94fe60f3cf)}, /* 10^155 */
    {UINT64_C(0x5f777dac257fc301), UINT64_C(0x6abed543feb3f63f)}, /* 10^154 */
    {UINT64_C(0x4c5f97bceacc9c01), UINT64_C(0x3bcbddcffef65e99)}, /* 10^153 */
    {UINT64_C(0x7a328c6177adc668), UINT64_C(0x5fac961997f0975b)}, /* 10^152 */
    {UINT64_C(0x61c209e792f16b86), UINT64_C(0x7fbd44e1465a12af)}, /* 10^151 */
    {UINT64_C(0x4e34d4b9425abc6b), UINT64_C(0x7fca9d810514dbbf)}, /* 10^150 */
    {UINT64_C(0x7d21545b9d5dfa46), UINT64_C(0x32ddc8ce6e87c5ff)}, /* 10^149 */
    {UINT64_C(0x641aa9e2e44b2e9e), UINT64_C(0x5be4a0a525396b32)}, /* 10^148 */
    {UINT64_C(0x501554b5836f587e), UINT64_C(0x7cb6e6ea842def5c)}, /* 10^147 */
    {UINT64_C(0x4011109135f2ad32), UINT64_C(0x30925255368b25e3)}, /* 10^146 */
    {UINT64_C(0x6681b41b89844850), UINT64_C(0x4db6ea21f0dea304)}, /* 10^145 */
    {UINT64_C(0x52015ce2d469d373), UINT64_C(0x57c5881b2718826a)}, /* 10^144 */
    {UINT64_C(0x419ab0b576bb0f8f), UINT64_C(0x5fd139af527a01ef)}, /* 10^143 */
    {UINT64_C(0x68f781225791b27f), UINT64_C(0x4c81f5e550c3364a)}, /* 10^142 */
    {UINT64_C(0x53f9341b79415b99), UINT64_C(0x239b2b1dda35c508)}, /* 10^141 */
    {UINT64_C(0x432dc3492dcde2e1), UINT64_C(0x02e288e4ae916a6d)}, /* 10^140 */
    {UINT64_C(0x6b7c6ba849496b01), UINT64_C(0x516a74a1174f10ae)}, /* 10^139 */
    {UINT64_C(0x55fd22ed076def34), UINT64_C(0x4121f6e745d8da25)}, /* 10^138 */
    {UINT64_C(0x44ca82573924bf5d), UINT64_C(0x1a8192529e4714eb)}, /* 10^137 */
    {UINT64_C(0x6e10d08b8ea1322e), UINT64_C(0x5d9c1d50fd3e87dd)}, /* 10^136 */
    {UINT64_C(0x580d73a2d880f4f2), UINT64_C(0x17b01773fdcb9fe4)}, /* 10^135 */
    {UINT64_C(0x4671294f139a5d8e), UINT64_C(0x4626792997d61984)}, /* 10^134 */
    {UINT64_C(0x70b50ee4ec2a2f4a), UINT64_C(0x3d0a5b75bfbcf59f)}, /* 10^133 */
    {UINT64_C(0x5a2a7250bcee8c3b), UINT64_C(0x4a6eaf916630c47f)}, /* 10^132 */
    {UINT64_C(0x4821f50d63f209c9), UINT64_C(0x21f2260deb5a36cc)}, /* 10^131 */
    {UINT64_C(0x736988156cb6760e), UINT64_C(0x69837016455d247a)}, /* 10^130 */
    {UINT64_C(0x5c546cddf091f80b), UINT64_C(0x6e02c011d1175062)}, /* 10^129 */
    {UINT64_C(0x49dd23e4c074c66f), UINT64_C(0x719bccdb0dac404e)}, /* 10^128 */
    {UINT64_C(0x762e9fd467213d7f), UINT64_C(0x68f947c4e2ad33b0)}, /* 10^127 */
    {UINT64_C(0x5e8bb3105280fdff), UINT64_C(0x6d94396a4ef0f627)}, /* 10^126 */
    {UINT64_C(0x4ba2f5a6a8673199), UINT64_C(0x3e102deea58d91b9)}, /* 10^125 */
    {UINT64_C(0x7904bc3dda3eb5c2), UINT64_C(0x3019e3176f48e927)}, /* 10^124 */
    {UINT64_C(0x60d09697e1cbc49b), UINT64_C(0x4014b5ac590720ec)}, /* 10^123 */
    {UINT64_C(0x4d73abacb4a303af), UINT64_C(0x4cdd5e237a6c1a57)}, /* 10^122 */
    {UINT64_C(0x7bec45e12104d2b2), UINT64_C(0x47c8969f2a46908a)}, /* 10^121 */
    {UINT64_C(0x63236b1a80d0a88e), UINT64_C(0x6ca0787f5505406f)}, /* 10^120 */
    {UINT64_C(0x4f4f88e200a6ed3f), UINT64_C(0x0a19f9ff773766bf)}, /* 10^119 */
    {UINT64_C(0x7ee5a7d0010b1531), UINT64_C(0x5cf65ccbf1f23dfe)}, /* 10^118 */
    {UINT64_C(0x6584864000d5aa8e), UINT64_C(0x172b7d6ff4c1cb32)}, /* 10^117 */
    {UINT64_C(0x5136d1cccd77bba4), UINT64_C(0x78ef978cc3ce3c28)}, /* 10^116 */
    {UINT64_C(0x40f8a7d70ac62fb7), UINT64_C(0x13f2dfa3cfd83020)}, /* 10^115 */
    {UINT64_C(0x67f43fbe77a37f8b), UINT64_C(0x398499061959e699)}, /* 10^114 */
    {UINT64_C(0x5329cc985fb5ffa2), UINT64_C(0x6136e0d1ade18548)}, /* 10^113 */
    {UINT64_C(0x4287d6e04c91994f), UINT64_C(0x00f8b3daf181376d)}, /* 10^112 */
    {UINT64_C(0x6a72f166e0e8f54b), UINT64_C(0x1b27862b1c01f247)}, /* 10^111 */
    {UINT64_C(0x5528c11f1a53f76f), UINT64_C(0x2f52d1bc1667f506)}, /* 10^110 */
    {UINT64_C(0x44209a7f48432c59), UINT64_C(0x0c424163451ff738)}, /* 10^109 */
    {UINT64_C(0x6d00f7320d3846f4), UINT64_C(0x7a039bd208332526)}, /* 10^108 */
    {UINT64_C(0x5733f8f4d76038c3), UINT64_C(0x7b361641a028ea85)}, /* 10^107 */
    {UINT64_C(0x45c32d90ac4cfa36), UINT64_C(0x2f5e78348020bb9e)}, /* 10^106 */
    {UINT64_C(0x6f9eaf4de07b29f0), UINT64_C(0x4bca59ed99cdf8fc)}, /* 10^105 */
    {UINT64_C(0x594bbf71806287f3), UINT64_C(0x563b7b247b0b2d96)}, /* 10^104 */
    {UINT64_C(0x476fcc5acd1b9ff6), UINT64_C(0x11c92f50626f57ac)}, /* 10^103 */
    {UINT64_C(0x724c7a2ae1c5ccbd), UINT64_C(0x02db7ee703e55912)}, /* 10^102 */
    {UINT64_C(0x5b7061bbe7d17097), UINT64_C(0x1be2cbec031de0dc)}, /* 10^101 */
    {UINT64_C(0x4926b496530df3ac), UINT64_C(0x164f09899c17e716)}, /* 10^100 */
    {UINT64_C(0x750aba8a1e7cb913), UINT64_C(0x3d4b4275c68ca4f0)}, /* 10^99 */
    {UINT64_C(0x5da22ed4e530940f), UINT64_C(0x4aa29b916ba3b726)}, /* 10^98 */
    {UINT64_C(0x4ae825771dc07672), UINT64_C(0x6ee87c74561c9285)}, /* 10^97 */
    {UINT64_C(0x77d9d58b62cd8a51), UINT64_C(0x3173fa53bcfa8408)}, /* 10^96 */
    {UINT64_C(0x5fe177a2b5713b74), UINT64_C(0x278ffb7630c869a0)}, /* 10^95 */
    {UINT64_C(0x4cb45fb55df42f90), UINT64_C(0x1fa662c4f3d387b3)}, /* 10^94 */
    {UINT64_C(0x7aba32bbc986b280), UINT64_C(0x32a3d13b1fb8d91f)}, /* 10^93 */
    {UINT64_C(0x622e8efca1388ecd), UINT64_C(0x0ee9742f4c93e0e6)}, /* 10^92 */
    {UINT64_C(0x4e8ba596e760723d), UINT64_C(0x58bac3590a0fe71e)}, /* 10^91 */
    {UINT64_C(0x7dac3c24a5671d2f), UINT64_C(0x412ad228101971c9)}, /* 10^90 */
    {UINT64_C(0x6489c9b6eab8e426), UINT64_C(0x00ef0e8673478e3b)}, /* 10^89 */
    {UINT64_C(0x506e3af8bbc71ceb), UINT64_C(0x1a58d86b8f6c71c9)}, /* 10^88 */
    {UINT64_C(0x40582f2d6305b0bc), UINT64_C(0x1513e0560c56c16e)}, /* 10^87 */
    {UINT64_C(0x66f37eaf04d5e793), UINT64_C(0x3b530089ad579be2)}, /* 10^86 */
    {UINT64_C(0x525c6558d0ab1fa9), UINT64_C(0x15dc006e2446164f)}, /* 10^85 */
    {UINT64_C(0x41e384470d55b2ed), UINT64_C(0x5e4999f1b69e783f)}, /* 10^84 */
    {UINT64_C(0x696c06d81555eb15), UINT64_C(0x7d428fe92430c065)}, /* 10^83 */
    {UINT64_C(0x54566be0111188de), UINT64_C(0x31020cba835a3384)}, /* 10^82 */
    {UINT64_C(0x4378564cda746d7e), UINT64_C(0x5a680a2ecf7b5c69)}, /* 10^81 */
    {UINT64_C(0x6bf3bd47c3ed7bfd), UINT64_C(0x770cdd17b25efa42)}, /* 10^80 */
    {UINT64_C(0x565c976c9cbdfccb), UINT64_C(0x1270b0dfc1e59502)}, /* 10^79 */
    {UINT64_C(0x4516df8a16fe63d5), UINT64_C(0x5b8d5a4c9b1e10ce)}, /* 10^78 */
    {UINT64_C(0x6e8aff4357fd6c89), UINT64_C(0x127bc3adc4fce7b0)}, /* 10^77 */
    {UINT64_C(0x586f329c466456d4), UINT64_C(0x0ec96957d0ca52f3)}, /* 10^76 */
    {UINT64_C(0x46bf5bb038504576), UINT64_C(0x3f07877973d50f29)}, /* 10^75 */
    {UINT64_C(0x71322c4d26e6d58a), UINT64_C(0x31a5a58f1fbb4b75)}, /* 10^74 */
    {UINT64_C(0x5a8e89d75252446e), UINT64_C(0x5aeaead8e62f6f91)}, /* 10^73 */
    {UINT64_C(0x487207df750e9d25), UINT64_C(0x2f22557a51bf8c74)}, /* 10^72 */
    {UINT64_C(0x73e9a63254e42ea2), UINT64_C(0x1836ef2a1c65ad86)}, /* 10^71 */
    {UINT64_C(0x5cbaeb5b771cf21b), UINT64_C(0x2cf8bf54e3848ad2)}, /* 10^70 */
    {UINT64_C(0x4a2f22af927d8e7c), UINT64_C(0x23fa32aa4f9d3bdb)}, /* 10^69 */
    {UINT64_C(0x76b1d118ea627d93), UINT64_C(0x5329eaaa18fb92f8)}, /* 10^68 */
    {UINT64_C(0x5ef4a74721e86476), UINT64_C(0x0f54bbbb472fa8c6)}, /* 10^67 */
    {UINT64_C(0x4bf6ec38e7ed1d2b), UINT64_C(0x25dd62fc38f2ed6c)}, /* 10^66 */
    {UINT64_C(0x798b138e3fe1c845), UINT64_C(0x22fbd1938e517bdf)}, /* 10^65 */
    {UINT64_C(0x613c0fa4ffe7d36a), UINT64_C(0x4f2fdadc71dac97f)}, /* 10^64 */
    {UINT64_C(0x4dc9a61d998642bb), UINT64_C(0x58f3157d27e23acc)}, /* 10^63 */
    {UINT64_C(0x7c75d695c2706ac5), UINT64_C(0x74b82261d969f7ad)}, /* 10^62 */
    {UINT64_C(0x63917877cec0556b), UINT64_C(0x10934eb4adee5fbe)}, /* 10^61 */
    {UINT64_C(0x4fa793930bcd1122), UINT64_C(0x4075d8908b251965)}, /* 10^60 */
    {UINT64_C(0x7f7285b812e1b504), UINT64_C(0x00bc8db411d4f56e)}, /* 10^59 */
    {UINT64_C(0x65f537c675815d9c), UINT64_C(0x66fd3e29a7dd9125)}, /* 10^58 */
    {UINT64_C(0x5190f96b91344ae3), UINT64_C(0x6bfdcb54864ada84)}, /* 10^57 */
    {UINT64_C(0x4140c78940f6a24f), UINT64_C(0x6ffe3c439ea2486a)}, /* 10^56 */
    {UINT64_C(0x6867a5a867f103b2), UINT64_C(0x7ffd2d38fdd073dc)}, /* 10^55 */
    {UINT64_C(0x53861e2053273628), UINT64_C(0x6664242d97d9f64a)}, /* 10^54 */
    {UINT64_C(0x42d1b1b375b8f820), UINT64_C(0x51e9b68adfe191d5)}, /* 10^53 */
    {UINT64_C(0x6ae91c5255f4c034), UINT64_C(0x1ca924116635b621)}, /* 10^52 */
    {UINT64_C(0x558749db77f70029), UINT64_C(0x63ba83411e915e81)}, /* 10^51 */
    {UINT64_C(0x446c3b15f9926687), UINT64_C(0x6962029a7edab201)}, /* 10^50 */
    {UINT64_C(0x6d79f82328ea3da6), UINT64_C(0x0f03375d97c45001)}, /* 10^49 */
    {UINT64_C(0x5794c6828721caeb), UINT64_C(0x259c2c4adfd04001)}, /* 10^48 */
    {UINT64_C(0x46109eced2816f22), UINT64_C(0x5149bd08b30d0001)}, /* 10^47 */
    {UINT64_C(0x701a97b150cf1837), UINT64_C(0x3542c80deb480001)}, /* 10^46 */
    {UINT64_C(0x59aedfc10d7279c5), UINT64_C(0x7768a00b22a00001)}, /* 10^45 */
    {UINT64_C(0x47bf19673df52e37), UINT64_C(0x79208008e8800001)}, /* 10^44 */
    {UINT64_C(0x72cb5bd86321e38c), UINT64_C(0x5b67334174000001)}, /* 10^43 */
    {UINT64_C(0x5bd5e313828182d6), UINT64_C(0x7c528f6790000001)}, /* 10^42 */
    {UINT64_C(0x4977e8dc68679bdf), UINT64_C(0x16a872b940000001)}, /* 10^41 */
    {UINT64_C(0x758ca7c70d7292fe), UINT64_C(0x5773eac200000001)}, /* 10^40 */
    {UINT64_C(0x5e0a1fd271287598), UINT64_C(0x45f6556800000001)}, /* 10^39 */
    {UINT64_C(0x4b3b4ca85a86c47a), UINT64_C(0x04c5112000000001)}, /* 10^38 */
    {UINT64_C(0x785ee10d5da46d90), UINT64_C(0x07a1b50000000001)}, /* 10^37 */
    {UINT64_C(0x604be73de4838ad9), UINT64_C(0x52e7c40000000001)}, /* 10^36 */
    {UINT64_C(0x4d0985cb1d3608ae), UINT64_C(0x0f1fd00000000001)}, /* 10^35 */
    {UINT64_C(0x7b426fab61f00de3), UINT64_C(0x31cc800000000001)}, /* 10^34 */
    {UINT64_C(0x629b8c891b267182), UINT64_C(0x5b0a000000000001)}, /* 10^33 */
    {UINT64_C(0x4ee2d6d415b85ace), UINT64_C(0x7c08000000000001)}, /* 10^32 */
    {UINT64_C(0x7e37be2022c0914b), UINT64_C(0x1340000000000001)}, /* 10^31 */
    {UINT64_C(0x64f964e68233a76f), UINT64_C(0x2900000000000001)}, /* 10^30 */
    {UINT64_C(0x50c783eb9b5c85f2), UINT64_C(0x5400000000000001)}, /* 10^29 */
    {UINT64_C(0x409f9cbc7c4a04c2), UINT64_C(0x1000000000000001)}, /* 10^28 */
    {UINT64_C(0x6765c793fa10079d), UINT64_C(0x0000000000000001)}, /* 10^27 */
    {UINT64_C(0x52b7d2dcc80cd2e4), UINT64_C(0x0000000000000001)}, /* 10^26 */
    {UINT64_C(0x422ca8b0a00a4250), UINT64_C(0x0000000000000001)}, /* 10^25 */
    {UINT64_C(0x69e10de76676d080), UINT64_C(0x0000000000000001)}, /* 10^24 */
    {UINT64_C(0x54b40b1f852bda00), UINT64_C(0x0000000000000001)}, /* 10^23 */
    {UINT64_C(0x43c33c1937564800), UINT64_C(0x0000000000000001)}, /* 10^22 */
    {UINT64_C(0x6c6b935b8bbd4000), UINT64_C(0x0000000000000001)}, /* 10^21 */
    {UINT64_C(0x56bc75e2d6310000), UINT64_C(0x0000000000000001)}, /* 10^20 */
    {UINT64_C(0x4563918244f40000), UINT64_C(0x0000000000000001)}, /* 10^19 */
    {UINT64_C(0x6f05b59d3b200000), UINT64_C(0x0000000000000001)}, /* 10^18 */
    {UINT64_C(0x58d15e1762800000), UINT64_C(0x0000000000000001)}, /* 10^17 */
    {UINT64_C(0x470de4df82000000), UINT64_C(0x0000000000000001)}, /* 10^16 */
    {UINT64_C(0x71afd498d0000000), UINT64_C(0x0000000000000001)}, /* 10^15 */
    {UINT64_C(0x5af3107a40000000), UINT64_C(0x0000000000000001)}, /* 10^14 */
    {UINT64_C(0x48c2739500000000), UINT64_C(0x0000000000000001)}, /* 10^13 */
    {UINT64_C(0x746a528800000000), UINT64_C(0x0000000000000001)}, /* 10^12 */
    {UINT64_C(0x5d21dba000000000), UINT64_C(0x0000000000000001)}, /* 10^11 */
    {UINT64_C(0x4a817c8000000000), UINT64_C(0x0000000000000001)}, /* 10^10 */
    {UINT64_C(0x7735940000000000), UINT64_C(0x0000000000000001)}, /* 10^9 */
    {UINT64_C(0x5f5e100000000000), UINT64_C(0x0000000000000001)}, /* 10^8 */
    {UINT64_C(0x4c4b400000000000), UINT64_C(0x0000000000000001)}, /* 10^7 */
    {UINT64_C(0x7a12000000000000), UINT64_C(0x0000000000000001)}, /* 10^6 */
    {UINT64_C(0x61a8000000000000), UINT64_C(0x0000000000000001)}, /* 10^5 */
    {UINT64_C(0x4e20000000000000), UINT64_C(0x0000000000000001)}, /* 10^4 */
    {UINT64_C(0x7d00000000000000), UINT64_C(0x0000000000000001)}, /* 10^3 */
    {UINT64_C(0x6400000000000000), UINT64_C(0x0000000000000001)}, /* 10^2 */
    {UINT64_C(0x5000000000000000), UINT64_C(0x0000000000000001)}, /* 10^1 */
    {UINT64_C(0x4000000000000000), UINT64_C(0x0000000000000001)}, /* 10^0 */
    {UINT64_C(0x6666666666666666), UINT64_C(0x3333333333333334)}, /* 10^-1 */
    {UINT64_C(0x51eb851eb851eb85), UINT64_C(0x0f5c28f5c28f5c29)}, /* 10^-2 */
    {UINT64_C(0x4189374bc6a7ef9d), UINT64_C(0x5916872b020c49bb)}, /* 10^-3 */
    {UINT64_C(0x68db8bac710cb295), UINT64_C(0x74f0d844d013a92b)}, /* 10^-4 */
    {UINT64_C(0x53e2d6238da3c211), UINT64_C(0x43f3e0370cdc8755)}, /* 10^-5 */
    {UINT64_C(0x431bde82d7b634da), UINT64_C(0x698fe69270b06c44)}, /* 10^-6 */
    {UINT64_C(0x6b5fca6af2bd215e), UINT64_C(0x0f4ca41d811a46d4)}, /* 10^-7 */
    {UINT64_C(0x55e63b88c230e77e), UINT64_C(0x3f70834acdae9f10)}, /* 10^-8 */
    {UINT64_C(0x44b82fa09b5a52cb), UINT64_C(0x4c5a02a23e254c0d)}, /* 10^-9 */
    {UINT64_C(0x6df37f675ef6eadf), UINT64_C(0x2d5cd10396a21347)}, /* 10^-10 */
    {UINT64_C(0x57f5ff85e592557f), UINT64_C(0x3de3da69454e75d3)}, /* 10^-11 */
    {UINT64_C(0x465e6604b7a84465), UINT64_C(0x7e4fe1edd10b9175)}, /* 10^-12 */
    {UINT64_C(0x709709a125da0709), UINT64_C(0x4a19697c81ac1bef)}, /* 10^-13 */
    {UINT64_C(0x5a126e1a84ae6c07), UINT64_C(0x54e1213067bce326)}, /* 10^-14 */
    {UINT64_C(0x480ebe7b9d58566c), UINT64_C(0x43e74dc052fd8285)}, /* 10^-15 */
    {UINT64_C(0x734aca5f6226f0ad), UINT64_C(0x530baf9a1e626a6d)}, /* 10^-16 */
    {UINT64_C(0x5c3bd5191b525a24), UINT64_C(0x426fbfae7eb521f1)}, /* 10^-17 */
    {UINT64_C(0x49c97747490eae83), UINT64_C(0x4ebfcc8b9890e7f4)}, /* 10^-18 */
    {UINT64_C(0x760f253edb4ab0d2), UINT64_C(0x4acc7a78f41b0cba)}, /* 10^-19 */
    {UINT64_C(0x5e72843249088d75), UINT64_C(0x223d2ec729af3d62)}, /* 10^-20 */
    {UINT64_C(0x4b8ed0283a6d3df7), UINT64_C(0x34fdbf05baf29781)}, /* 10^-21 */
    {UINT64_C(0x78e480405d7b9658), UINT64_C(0x54c931a2c4b758cf)}, /* 10^-22 */
    {UINT64_C(0x60b6cd004ac94513), UINT64_C(0x5d6dc14f03c5e0a5)}, /* 10^-23 */
    {UINT64_C(0x4d5f0a66a23a9da9), UINT64_C(0x31249aa59c9e4d51)}, /* 10^-24 */
    {UINT64_C(0x7bcb43d769f762a8), UINT64_C(0x4ea0f76f60fd4882)}, /* 10^-25 */
    {UINT64_C(0x63090312bb2c4eed), UINT64_C(0x254d92bf80caa068)}, /* 10^-26 */
    {UINT64_C(0x4f3a68dbc8f03f24), UINT64_C(0x1dd7a89933d54d20)}, /* 10^-27 */
    {UINT64_C(0x7ec3daf941806506), UINT64_C(0x62f2a75b86221500)}, /* 10^-28 */
    {UINT64_C(0x65697bfa9acd1d9f), UINT64_C(0x025bb91604e810cd)}, /* 10^-29 */
    {UINT64_C(0x51212ffbaf0a7e18), UINT64_C(0x684960de6a5340a4)}, /* 10^-30 */
    {UINT64_C(0x40e7599625a1fe7a), UINT64_C(0x203ab3e521dc33b6)}, /* 10^-31 */
    {UINT64_C(0x67d88f56a29cca5d), UINT64_C(0x19f7863b696052bd)}, /* 10^-32 */
    {UINT64_C(0x5313a5dee87d6eb0), UINT64_C(0x7b2c6b62bab37564)}, /* 10^-33 */
    {UINT64_C(0x42761e4bed31255a), UINT64_C(0x2f56bc4efbc2c450)}, /* 10^-34 */
    {UINT64_C(0x6a5696dfe1e83bc3), UINT64_C(0x655793b192d13a1a)}, /* 10^-35 */
    {UINT64_C(0x5512124cb4b9c969), UINT64_C(0x377942f475742e7b)}, /* 10^-36 */
    {UINT64_C(0x440e750a2a2e3aba), UINT64_C(0x5f9435905df68b96)}, /* 10^-37 */
    {UINT64_C(0x6ce3ee76a9e3912a), UINT64_C(0x65b9ef4d63241289)}, /* 10^-38 */
    {UINT64_C(0x571cbec554b60dbb), UINT64_C(0x6afb25d782834207)}, /* 10^-39 */
    {UINT64_C(0x45b0989ddd5e7163), UINT64_C(0x08c8eb12cecf6806)}, /* 10^-40 */
    {UINT64_C(0x6f80f42fc8971bd1), UINT64_C(0x5adb11b7b14bd9a3)}, /* 10^-41 */
    {UINT64_C(0x5933f68ca078e30e), UINT64_C(0x157c0e2c8dd647b5)}, /* 10^-42 */
    {UINT64_C(0x475cc53d4d2d8271), UINT64_C(0x5dfcd823a4ab6c91)}, /* 10^-43 */
    {UINT64_C(0x722e086215159d82), UINT64_C(0x632e269f6ddf141b)}, /* 10^-44 */
    {UINT64_C(0x5b5806b4ddaae468), UINT64_C(0x4f581ee5f17f4349)}, /* 10^-45 */
    {UINT64_C(0x49133890b1558386), UINT64_C(0x72ace584c1329c3b)}, /* 10^-46 */
    {UINT64_C(0x74eb8db44eef38d7), UINT64_C(0x6aae3c079b842d2a)}, /* 10^-47 */
    {UINT64_C(0x5d893e29d8bf60ac), UINT64_C(0x5558300616035755)}, /* 10^-48 */
    {UINT64_C(0x4ad431bb13cc4d56), UINT64_C(0x7779c004de6912ab)}, /* 10^-49 */
    {UINT64_C(0x77b9e92b52e07bbe), UINT64_C(0x258f99a163db5111)}, /* 10^-50 */
    {UINT64_C(0x5fc7edbc424d2fcb), UINT64_C(0x37a614811caf740d)}, /* 10^-51 */
    {UINT64_C(0x4c9ff163683dbfd5), UINT64_C(0x7951aa00e3bf900b)}, /* 10^-52 */
    {UINT64_C(0x7a998238a6c932ef), UINT64_C(0x754f7667d2cc19ab)}, /* 10^-53 */
    {UINT64_C(0x6214682d523a8f26), UINT64_C(0x2aa5f8530f09ae22)}, /* 10^-54 */
    {UINT64_C(0x4e76b9bddb620c1e), UINT64_C(0x55519375a5a1581b)}, /* 10^-55 */
    {UINT64_C(0x7d8ac2c95f034697), UINT64_C(0x3bb5b8bc3c3559c5)}, /* 10^-56 */
    {UINT64_C(0x646f023ab2690545), UINT64_C(0x7c9160969691149e)}, /* 10^-57 */
    {UINT64_C(0x5058ce955b87376b), UINT64_C(0x16dab3ababa743b2)}, /* 10^-58 */
    {UINT64_C(0x40470baaaf9f5f88), UINT64_C(0x78aef622efb902f5)}, /* 10^-59 */
    {UINT64_C(0x66d812aab29898db), UINT64_C(0x0de4bd04b2c19e54)}, /* 10^-60 */
    {UINT64_C(0x524675555bad4715), UINT64_C(0x57ea30d08f014b76)}, /* 10^-61 */
    {UINT64_C(0x41d1f7777c8a9f44), UINT64_C(0x4654f3da0c01092c)}, /* 10^-62 */
    {UINT64_C(0x694ff258c7443207), UINT64_C(0x23bb1fc346680eac)}, /* 10^-63 */
    {UINT64_C(0x543ff513d29cf4d2), UINT64_C(0x4fc8e635d1ecd88a)}, /* 10^-64 */
    {UINT64_C(0x43665da9754a5d75), UINT64_C(0x263a51c4a7f0ad3b)}, /* 10^-65 */
    {UINT64_C(0x6bd6fc425543c8bb), UINT64_C(0x56c3b607731aaec4)}, /* 10^-66 */
    {UINT64_C(0x5645969b77696d62), UINT64_C(0x789c919f8f488bd0)}, /* 10^-67 */
    {UINT64_C(0x4504787c5f878ab5), UINT64_C(0x46e3a7b2d906d640)}, /* 10^-68 */
    {UINT64_C(0x6e6d8d93cc0c1122), UINT64_C(0x3e390c515b3e239a)}, /* 10^-69 */
    {UINT64_C(0x5857a4763cd6741b), UINT64_C(0x4b60d6a77c31b615)}, /* 10^-70 */
    {UINT64_C(0x46ac8391ca4529af), UINT64_C(0x55e7121f968e2b44)}, /* 10^-71 */
    {UINT64_C(0x711405b6106ea919), UINT64_C(0x0971b698f0e3786d)}, /* 10^-72 */
    {UINT64_C(0x5a766af80d255414), UINT64_C(0x078e2bad8d82c6bd)}, /* 10^-73 */
    {UINT64_C(0x485ebbf9a41ddcdc), UINT64_C(0x6c71bc8ad79bd231)}, /* 10^-74 */
    {UINT64_C(0x73cac65c39c96161), UINT64_C(0x2d82c7448c2c8382)}, /* 10^-75 */
    {UINT64_C(0x5ca23849c7d44de7), UINT64_C(0x3e023903a356cf9b)}, /* 10^-76 */
    {UINT64_C(0x4a1b603b06437185), UINT64_C(0x7e682d9c82abd949)}, /* 10^-77 */
    {UINT64_C(0x76923391a39f1c09), UINT64_C(0x4a4048fa6aac8edb)}, /* 10^-78 */
    {UINT64_C(0x5edb5c7482e5b007), UINT64_C(0x55003a61eef07249)}, /* 10^-79 */
    {UINT64_C(0x4be2b05d35848cd2), UINT64_C(0x773361e7f259f507)}, /* 10^-80 */
    {UINT64_C(0x796ab3c855a0e151), UINT64_C(0x3eb89ca6508fee71)}, /* 10^-81 */
    {UINT64_C(0x6122296d114d810d), UINT64_C(0x7efa16eb73a6585b)}, /* 10^-82 */
    {UINT64_C(0x4db4edf0daa4673e), UINT64_C(0x3261abef8fb846af)}, /* 10^-83 */
    {UINT64_C(0x7c54afe7c43a3eca), UINT64_C(0x1d691318e5f3a44b)}, /* 10^-84 */
    {UINT64_C(0x6376f31fd02e98a1), UINT64_C(0x64540f471e5c836f)}, /* 10^-85 */
    {UINT64_C(0x4f925c1973587a1b), UINT64_C(0x0376729f4b7d35f3)}, /* 10^-86 */
    {UINT64_C(0x7f50935bebc0c35e), UINT64_C(0x38bd84321261efeb)}, /* 10^-87 */
    {UINT64_C(0x65da0f7cbc9a35e5), UINT64_C(0x13cad0280eb4bfef)}, /* 10^-88 */
    {UINT64_C(0x517b3f96fd482b1d), UINT64_C(0x5ca240200bc3ccbf)}, /* 10^-89 */
    {UINT64_C(0x412f66126439bc17), UINT64_C(0x63b50019a3030a33)}, /* 10^-90 */
    {UINT64_C(0x684bd683d38f9359), UINT64_C(0x1f88002904d1a9ea)}, /* 10^-91 */
    {UINT64_C(0x536fdecfdc72dc47), UINT64_C(0x32d3335403daee55)}, /* 10^-92 */
    {UINT64_C(0x42bfe57316c249d2), UINT64_C(0x5bdc291003158b77)}, /* 10^-93 */
    {UINT64_C(0x6acca251be03a951), UINT64_C(0x12f9db4cd1bc1258)}, /* 10^-94 */
    {UINT64_C(0x557081dafe695440), UINT64_C(0x7594af70a7c9a847)}, /* 10^-95 */
    {UINT64_C(0x445a017bfebaa9cd), UINT64_C(0x4476f2c0863aed06)}, /* 10^-96 */
    {UINT64_C(0x6d5ccf2ccac442e2), UINT64_C(0x3a57eacda3917b3c)}, /* 10^-97 */
    {UINT64_C(0x577d728a3bd03581), UINT64_C(0x7b7988a482dac8fd)}, /* 10^-98 */
    {UINT64_C(0x45fdf53b630cf79b), UINT64_C(0x15fad3b6cf156d97)}, /* 10^-99 */
    {UINT64_C(0x6ffcbb923814bf5e), UINT64_C(0x565e1f8ae4ef15be)}, /* 10^-100 */
    {UINT64_C(0x5996fc74f9aa32b2), UINT64_C(0x11e4e608b725aaff)}, /* 10^-101 */
    {UINT64_C(0x47abfd2a6154f55b), UINT64_C(0x27ea51a0928488cc)}, /* 10^-102 */
    {UINT64_C(0x72acc843ceee555e), UINT64_C(0x7310829a84074146)}, /* 10^-103 */
    {UINT64_C(0x5bbd6d030bf1dde5), UINT64_C(0x42739baed005cdd2)}, /* 10^-104 */
    {UINT64_C(0x49645735a327e4b7), UINT64_C(0x4ec2e2f24004a4a8)}, /* 10^-105 */
    {UINT64_C(0x756d5855d1d96df2), UINT64_C(0x4ad16b1d333aa10c)}, /* 10^-106 */
    {UINT64_C(0x5df11377db1457f5), UINT64_C(0x2241227dc2954da3)}, /* 10^-107 */
    {UINT64_C(0x4b2742c648dd132a), UINT64_C(0x4e9a81fe35443e1c)}, /* 10^-108 */
    {UINT64_C(0x783ed13d4161b844), UINT64_C(0x175d9cc9eed39694)}, /* 10^-109 */
    {UINT64_C(0x603240fdcde7c69c), UINT64_C(0x7917b0a18bdc7876)}, /* 10^-110 */
    {UINT64_C(0x4cf500cb0b1fd217), UINT64_C(0x1412f3b46fe39392)}, /* 10^-111 */
    {UINT64_C(0x7b219ade7832e9be), UINT64_C(0x535185ed7fd285b6)}, /* 10^-112 */
    {UINT64_C(0x628148b1f9c25498), UINT64_C(0x42a79e57997537c5)}, /* 10^-113 */
    {UINT64_C(0x4ecdd3c1949b76e0), UINT64_C(0x3552e512e12a9304)}, /* 10^-114 */
    {UINT64_C(0x7e161f9c20f8be33), UINT64_C(0x6eeb081e3510eb39)}, /* 10^-115 */
    {UINT64_C(0x64de7fb01a609829), UINT64_C(0x3f226ce4f740bc2e)}, /* 10^-116 */
    {UINT64_C(0x50b1ffc0151a1354), UINT64_C(0x3281f0b72c33c9be)}, /* 10^-117 */
    {UINT64_C(0x408e66334414dc43), UINT64_C(0x42018d5f568fd498)}, /* 10^-118 */
    {UINT64_C(0x674a3d1ed354939f), UINT64_C(0x1ccf48988a7fba8d)}, /* 10^-119 */
    {UINT64_C(0x52a1ca7f0f76dc7f), UINT64_C(0x30a5d3ad3b99620b)}, /* 10^-120 */
    {UINT64_C(0x421b0865a5f8b065), UINT64_C(0x73b7dc8a96144e6f)}, /* 10^-121 */
    {UINT64_C(0x69c4da3c3cc11a3c), UINT64_C(0x52bfc7442353b0b1)}, /* 10^-122 */
    {UINT64_C(0x549d7b6363cdae96), UINT64_C(0x756639034f7626f4)}, /* 10^-123 */
    {UINT64_C(0x43b12f82b63e2545), UINT64_C(0x4451c735d92b525d)}, /* 10^-124 */
    {UINT64_C(0x6c4eb26abd303ba2), UINT64_C(0x3a1c71efc1deea2e)}, /* 10^-125 */
    {UINT64_C(0x56a55b889759c94e), UINT64_C(0x61b05b2634b254f2)}, /* 10^-126 */
    {UINT64_C(0x45511606df7b0772), UINT64_C(0x1af37c1e908eaa5b)}, /* 10^-127 */
    {UINT64_C(0x6ee8233e325e7250), UINT64_C(0x2b1f2cfdb41776f8)}, /* 10^-128 */
    {UINT64_C(0x58b9b5cb5b7ec1d9), UINT64_C(0x6f4c23fe29ac5f2d)}, /* 10^-129 */
    {UINT64_C(0x46faf7d5e2cbce47), UINT64_C(0x72a34ffe87bd18f1)}, /* 10^-130 */
    {UINT64_C(0x71918c896adfb073), UINT64_C(0x04387ffda5fb5b1b)}, /* 10^-131 */
    {UINT64_C(0x5adad6d4557fc05c), UINT64_C(0x0360666484c915af)}, /* 10^-132 */
    {UINT64_C(0x48af1243779966b0), UINT64_C(0x02b3851d3707448c)}, /* 10^-133 */
    {UINT64_C(0x744b506bf28f0ab3), UINT64_C(0x1dec082ebe720746)}, /* 10^-134 */
    {UINT64_C(0x5d090d2328726ef5), UINT64_C(0x64bcd358985b3905)}, /* 10^-135 */
    {UINT64_C(0x4a6da41c205b8bf7), UINT64_C(0x6a30a913ad15c738)}, /* 10^-136 */
    {UINT64_C(0x7715d36033c5acbf), UINT64_C(0x5d1aa81f7b560b8c)}, /* 10^-137 */
    {UINT64_C(0x5f44a919c3048a32), UINT64_C(0x7daeece5fc44d609)}, /* 10^-138 */
    {UINT64_C(0x4c36edae359d3b5b), UINT64_C(0x7e258a51969d7808)}, /* 10^-139 */
    {UINT64_C(0x79f17c49ef61f893), UINT64_C(0x16a276e8f0fbf33f)}, /* 10^-140 */
    {UINT64_C(0x618dfd07f2b4c6dc), UINT64_C(0x121b9253f3fcc299)}, /* 10^-141 */
    {UINT64_C(0x4e0b30d328909f16), UINT64_C(0x41afa84329970214)}, /* 10^-142 */
    {UINT64_C(0x7cdeb4850db431bd), UINT64_C(0x4f7f739ea8f19ced)}, /* 10^-143 */
    {UINT64_C(0x63e55d373e29c164), UINT64_C(0x3f99294bba5ae3f1)}, /* 10^-144 */
    {UINT64_C(0x4feab0f8fe87cde9), UINT64_C(0x7fadbaa2fb7be98d)}, /* 10^-145 */
    {UINT64_C(0x7fdde7f4ca72e30f), UINT64_C(0x7f7c5dd1925fdc15)}, /* 10^-146 */
    {UINT64_C(0x664b1ff7085be8d9), UINT64_C(0x4c637e4141e649ab)}, /* 10^-147 */
    {UINT64_C(0x51d5b32c06afed7a), UINT64_C(0x704f983434b83aef)}, /* 10^-148 */
    {UINT64_C(0x4177c2899ef32462), UINT64_C(0x26a6135cf6f9c8bf)}, /* 10^-149 */
    {UINT64_C(0x68bf9da8fe51d3d0), UINT64_C(0x3dd685618b294132)}, /* 10^-150 */
    {UINT64_C(0x53cc7e20cb74a973), UINT64_C(0x4b12044e08edcdc2)}, /* 10^-151 */
    {UINT64_C(0x4309fe80a2c3bac2), UINT64_C(0x6f419d0b3a57d7ce)}, /* 10^-152 */
    {UINT64_C(0x6b4330cdd1392ad1), UINT64_C(0x320294dec3bfbfb0)}, /* 10^-153 */
    {UINT64_C(0x55cf5a3e40fa88a7), UINT64_C(0x419baa4bcfcc995a)}, /* 10^-154 */
    {UINT64_C(0x44a5e1cb672ed3b9), UINT64_C(0x1ae2eea30ca3ade1)}, /* 10^-155 */
    {UINT64_C(0x6dd636123eb152c1), UINT64_C(0x77d17dd1add2afcf)}, /* 10^-156 */
    {UINT64_C(0x57de91a832277567), UINT64_C(0x797464a7be42263f)}, /* 10^-157 */
    {UINT64_C(0x464ba7b9c1b92ab9), UINT64_C(0x4790508631ce84ff)}, /* 10^-158 */
    {UINT64_C(0x70790c5c6928445c), UINT64_C(0x0c1a1a704fb0d4cc)}, /* 10^-159 */
    {UINT64_C(0x59fa7049edb9d049), UINT64_C(0x567b4859d95a43d6)}, /* 10^-160 */
    {UINT64_C(0x47fb8d07f161736e), UINT64_C(0x11fc39e17aae9cab)}, /* 10^-161 */
    {UINT64_C(0x732c14d98235857d), UINT64_C(0x032d2968c44a9445)}, /* 10^-162 */
    {UINT64_C(0x5c2343e134f79dfd), UINT64_C(0x4f575453d03ba9d1)}, /* 10^-163 */
    {UINT64_C(0x49b5cfe75d92e4ca), UINT64_C(0x72ac4376402fbb0e)}, /* 10^-164 */
    {UINT64_C(0x75efb30bc8eb07ab), UINT64_C(0x0446d256cd192b49)}, /* 10^-165 */
    {UINT64_C(0x5e595c096d88d2ef), UINT64_C(0x1d0575123dadbc3a)}, /* 10^-166 */
    {UINT64_C(0x4b7ab0078ad3dbf2), UINT64_C(0x4a6ac40e97be302f)}, /* 10^-167 */
    {UINT64_C(0x78c44cd8de1fc650), UINT64_C(0x771139b0f2c9e6b1)}, /* 10^-168 */
    {UINT64_C(0x609d0a4718196b73), UINT64_C(0x78da948d8f07ebc1)}, /* 10^-169 */
    {UINT64_C(0x4d4a6e9f467abc5c), UINT64_C(0x60aedd3e0c065634)}, /* 10^-170 */
    {UINT64_C(0x7baa4a9870c46094), UINT64_C(0x344afb9679a3bd20)}, /* 10^-171 */
    {UINT64_C(0x62eea2138d69e6dd), UINT64_C(0x103bfc78614fca80)}, /* 10^-172 */
    {UINT64_C(0x4f254e760abb1f17), UINT64_C(0x26966393810ca200)}, /* 10^-173 */
    {UINT64_C(0x7ea21723445e9825), UINT64_C(0x2423d2859b476999)}, /* 10^-174 */
    {UINT64_C(0x654e78e9037ee01d), UINT64_C(0x69b642047c392148)}, /* 10^-175 */
    {UINT64_C(0x510b93ed9c658017), UINT64_C(0x6e2b680396941aa0)}, /* 10^-176 */
    {UINT64_C(0x40d60ff149eaccdf), UINT64_C(0x71bc53361210154d)}, /* 10^-177 */
    {UINT64_C(0x67bce64edcaae166), UINT64_C(0x1c6085235019bbae)}, /* 10^-178 */
    {UINT64_C(0x52fd850be3bbe784), UINT64_C(0x7d1a041c40149625)}, /* 10^-179 */
    {UINT64_C(0x42646a6fe9631f9d), UINT64_C(0x4a7b367d0010781d)}, /* 10^-180 */
    {UINT64_C(0x6a3a43e642383295), UINT64_C(0x5d91f0c8001a59c8)}, /* 10^-181 */
    {UINT64_C(0x54fb698501c68ede), UINT64_C(0x17a7f3d3334847d4)}, /* 10^-182 */
    {UINT64_C(0x43fc546a67d20be4), UINT64_C(0x79532975c2a03976)}, /* 10^-183 */
    {UINT64_C(0x6cc6ed770c83463b), UINT64_C(0x0eeb75893766c256)}, /* 10^-184 */
    {UINT64_C(0x57058ac5a39c382f), UINT64_C(0x25892ad42c523512)}, /* 10^-185 */
    {UINT64_C(0x459e089e1c7cf9bf), UINT64_C(0x37a0ef102374f742)}, /* 10^-186 */
    {UINT64_C(0x6f6340fcfa618f98), UINT64_C(0x59017e8038bb2536)}, /* 10^-187 */
    {UINT64_C(0x591c33fd951ad946), UINT64_C(0x7a67986693c8ea91)}, /* 10^-188 */
    {UINT64_C(0x4749c33144157a9f), UINT64_C(0x151fad1edca0bba8)}, /* 10^-189 */
    {UINT64_C(0x720f9eb539bbf765), UINT64_C(0x0832ae97c76792a5)}, /* 10^-190 */
    {UINT64_C(0x5b3fb22a94965f84), UINT64_C(0x068ef21305ec7551)}, /* 10^-191 */
    {UINT64_C(0x48ffc1bbaa11e603), UINT64_C(0x1ed8c1a8d189f774)}, /* 10^-192 */
    {UINT64_C(0x74cc692c434fd66b), UINT64_C(0x4af4690e1c0ff253)}, /* 10^-193 */
    {UINT64_C(0x5d705423690cab89), UINT64_C(0x225d20d816732843)}, /* 10^-194 */
    {UINT64_C(0x4ac0434f873d5607), UINT64_C(0x35174d79ab8f5369)}, /* 10^-195 */
    {UINT64_C(0x779a054c0b955672), UINT64_C(0x21bee25c45b21f0e)}, /* 10^-196 */
    {UINT64_C(0x5fae6aa33c77785b), UINT64_C(0x3498b5169e2818d8)}, /* 10^-197 */
    {UINT64_C(0x4c8b888296c5f9e2), UINT64_C(0x5d46f7454b534713)}, /* 10^-198 */
    {UINT64_C(0x7a78da6a8ad65c9d), UINT64_C(0x7ba4bed545520b52)}, /* 10^-199 */
    {UINT64_C(0x61fa48553bdeb07e), UINT64_C(0x2fb6ff110441a2a8)}, /* 10^-200 */
    {UINT64_C(0x4e61d37763188d31), UINT64_C(0x72f8cc0d9d014eed)}, /* 10^-201 */
    {UINT64_C(0x7d6952589e8daeb6), UINT64_C(0x1e5ae015c80217e1)}, /* 10^-202 */
    {UINT64_C(0x645441e07ed7bef8), UINT64_C(0x1848b344a001acb4)}, /* 10^-203 */
    {UINT64_C(0x504367e6cbdfcbf9), UINT64_C(0x603a2903b3348a2a)}, /* 10^-204 */
    {UINT64_C(0x4035ecb8a3196ffb), UINT64_C(0x002e873628f6d4ee)}, /* 10^-205 */
    {UINT64_C(0x66bcadf43828b32b), UINT64_C(0x19e40b89db2487e3)}, /* 10^-206 */
    {UINT64_C(0x52308b29c686f5bc), UINT64_C(0x14b66fa17c1d3983)}, /* 10^-207 */
    {UINT64_C(0x41c06f549ed25e30), UINT64_C(0x1091f2e7967dc79c)}, /* 10^-208 */
    {UINT64_C(0x6933e554315096b3), UINT64_C(0x341cb7d8f0c93f5f)}, /* 10^-209 */
    {UINT64_C(0x542984435aa6def5), UINT64_C(0x767d5fe0c0a0ff80)}, /* 10^-210 */
    {UINT64_C(0x435469cf7bb8b25e), UINT64_C(0x2b977fe70080cc66)}, /* 10^-211 */
    {UINT64_C(0x6bba42e592c11d63), UINT64_C(0x5f58cca4cd9ae0a3)}, /* 10^-212 */
    {UINT64_C(0x562e9beadbcdb11c), UINT64_C(0x4c470a1d7148b3b6)}, /* 10^-213 */
    {UINT64_C(0x44f216557ca48db0), UINT64_C(0x3d05a1b1276d5c92)}, /* 10^-214 */
    {UINT64_C(0x6e5023bbfaa0e2b3), UINT64_C(0x7b3c35e83f1560e9)}, /* 10^-215 */
    {UINT64_C(0x58401c96621a4ef6), UINT64_C(0x2f635e5365aab3ed)}, /* 10^-216 */
    {UINT64_C(0x4699b0784e7b725e), UINT64_C(0x591c4b75eaeef658)}, /* 10^-217 */
    {UINT64_C(0x70f5e726e3f8b6fd), UINT64_C(0x74fa125644b18a26)}, /* 10^-218 */
    {UINT64_C(0x5a5e5285832d5f31), UINT64_C(0x43fb41de9d5ad4eb)}, /* 10^-219 */
    {UINT64_C(0x484b75379c244c27), UINT64_C(0x4ffc34b2177bdd89)}, /* 10^-220 */
    {UINT64_C(0x73abeebf603a1372), UINT64_C(0x4cc6bab68bf96274)}, /* 10^-221 */
    {UINT64_C(0x5c898bcc4cfb42c2), UINT64_C(0x0a38955ed6611b90)}, /* 10^-222 */
    {UINT64_C(0x4a07a309d72f689b), UINT64_C(0x21c6dde5784dafa7)}, /* 10^-223 */
    {UINT64_C(0x76729e762518a75e), UINT64_C(0x693e2fd58d49190b)}, /* 10^-224 */
    {UINT64_C(0x5ec2185e8413b918), UINT64_C(0x5431bfde0aa0e0d5)}, /* 10^-225 */
    {UINT64_C(0x4bce79e536762dad), UINT64_C(0x29c1664b3bb3e711)}, /* 10^-226 */
    {UINT64_C(0x794a5ca1f0bd15e2), UINT64_C(0x0f9bd6dec5eca4e8)}, /* 10^-227 */
    {UINT64_C(0x61084a1b26fdab1b), UINT64_C(0x2616457f04bd50ba)}, /* 10^-228 */
    {UINT64_C(0x4da03b48ebfe227c), UINT64_C(0x1e783798d09773c8)}, /* 10^-229 */
    {UINT64_C(0x7c33920e46636a60), UINT64_C(0x30c058f480f252d9)}, /* 10^-230 */
    {UINT64_C(0x635c74d8384f884d), UINT64_C(0x0d66ad9067284247)}, /* 10^-231 */
    {UINT64_C(0x4f7d2a469372d370), UINT64_C(0x711ef14052869b6c)}, /* 10^-232 */
    {UINT64_C(0x7f2eaa0a85848581), UINT64_C(0x34fe4ecd50d75f14)}, /* 10^-233 */
    {UINT64_C(0x65beee6ed136d134), UINT64_C(0x2a650bd773df7f43)}, /* 10^-234 */
    {UINT64_C(0x51658b8bda9240f6), UINT64_C(0x551da312c319329c)}, /* 10^-235 */
    {UINT64_C(0x411e093caedb672b), UINT64_C(0x5db14f4235adc217)}, /* 10^-236 */
    {UINT64_C(0x68300ec77e2bd845), UINT64_C(0x7c4ee536bc49368a)}, /* 10^-237 */
    {UINT64_C(0x5359a56c64efe037), UINT64_C(0x7d0bea92303a9208)}, /* 10^-238 */
    {UINT64_C(0x42ae1df050bfe693), UINT64_C(0x173cbba8269541a0)}, /* 10^-239 */
    {UINT64_C(0x6ab02fe6e79970eb), UINT64_C(0x3ec792a6a422029a)}, /* 10^-240 */
    {UINT64_C(0x5559bfebec7ac0bc), UINT64_C(0x3239421ee9b4cee1)}, /* 10^-241 */
    {UINT64_C(0x4447ccbcbd2f0096), UINT64_C(0x5b6101b25490a581)}, /* 10^-242 */
    {UINT64_C(0x6d3fadfac84b3424), UINT64_C(0x2bce691d541aa268)}, /* 10^-243 */
    {UINT64_C(0x576624c8a03c29b6), UINT64_C(0x563eba7ddce21b87)}, /* 10^-244 */
    {UINT64_C(0x45eb50a08030215e), UINT64_C(0x78322ecb171b4939)}, /* 10^-245 */
    {UINT64_C(0x6fdee76733803564), UINT64_C(0x59e9e47824f87527)}, /* 10^-246 */
    {UINT64_C(0x597f1f85c2ccf783), UINT64_C(0x6187e9f9b72d2a86)}, /* 10^-247 */
    {UINT64_C(0x4798e6049bd72c69), UINT64_C(0x346cbb2e2c242205)}, /* 10^-248 */
    {UINT64_C(0x728e3cd42c8b7a42), UINT64_C(0x20adf849e039d007)}, /* 10^-249 */
    {UINT64_C(0x5ba4fd768a092e9b), UINT64_C(0x33be603b19c7d99f)}, /* 10^-250 */
    {UINT64_C(0x4950cac53b3a8baf), UINT64_C(0x42feb3627b0647b3)}, /* 10^-251 */
    {UINT64_C(0x754e113b91f745e5), UINT64_C(0x5197856a5e7072b8)}, /* 10^-252 */
    {UINT64_C(0x5dd80dc941929e51), UINT64_C(0x27ac6abb7ec05bc6)}, /* 10^-253 */
    {UINT64_C(0x4b133e3a9adbb1da), UINT64_C(0x52f05562cbcd1638)}, /* 10^-254 */
    {UINT64_C(0x781ec9f75e2c4fc4), UINT64_C(0x1e4d556adfae89f3)}, /* 10^-255 */
    {UINT64_C(0x6018a192b1bd0c9c), UINT64_C(0x7ea444557fbed4c3)}, /* 10^-256 */
    {UINT64_C(0x4ce0814227ca707d), UINT64_C(0x4bb69d1132ff109c)}, /* 10^-257 */
    {UINT64_C(0x7b00ced03faa4d95), UINT64_C(0x5f8a94e851981a93)}, /* 10^-258 */
    {UINT64_C(0x62670bd9cc883e11), UINT64_C(0x32d543ed0e134875)}, /* 10^-259 */
    {UINT64_C(0x4eb8d647d6d364da), UINT64_C(0x5bddcff0d80f6d2b)}, /* 10^-260 */
    {UINT64_C(0x7df48a0c8aebd491), UINT64_C(0x12fc7fe7c018aeab)}, /* 10^-261 */
    {UINT64_C(0x64c3a1a3a25643a7), UINT64_C(0x28c9ffec99ad5889)}, /* 10^-262 */
    {UINT64_C(0x509c814fb511cfb9), UINT64_C(0x0707fff07af113a1)}, /* 10^-263 */
    {UINT64_C(0x407d343fc40e3fc7), UINT64_C(0x1f39998d2f2742e7)}, /* 10^-264 */
    {UINT64_C(0x672eb9ffa016cc71), UINT64_C(0x7ec28f484b7204a4)}, /* 10^-265 */
    {UINT64_C(0x528bc7ffb345705b), UINT64_C(0x189ba5d36f8e6a1d)}, /* 10^-266 */
    {UINT64_C(0x42096ccc8f6ac048), UINT64_C(0x7a161e42bfa521b1)}, /* 10^-267 */
    {UINT64_C(0x69a8ae1418aacd41), UINT64_C(0x435696d132a1cf81)}, /* 10^-268 */
    {UINT64_C(0x5486f1a9ad557101), UINT64_C(0x1c454574288172ce)}, /* 10^-269 */
    {UINT64_C(0x439f27baf1112734), UINT64_C(0x169dd129ba0128a5)}, /* 10^-270 */
    {UINT64_C(0x6c31d92b1b4ea520), UINT64_C(0x242fb50f9001daa1)}, /* 10^-271 */
    {UINT64_C(0x568e4755af721db3), UINT64_C(0x368c90d940017bb4)}, /* 10^-272 */
    {UINT64_C(0x453e9f77bf8e7e29), UINT64_C(0x120a0d7a999ac95d)}, /* 10^-273 */
    {UINT64_C(0x6eca98bf98e3fd0e), UINT64_C(0x50101590f5c47561)}, /* 10^-274 */
    {UINT64_C(0x58a213cc7a4ffda5), UINT64_C(0x26734473f7d05de8)}, /* 10^-275 */
    {UINT64_C(0x46e80fd6c83ffe1d), UINT64_C(0x6b8f69f65fd9e4b9)}, /* 10^-276 */
    {UINT64_C(0x71734c8ad9fffcfc), UINT64_C(0x45b24323cc8fd45c)}, /* 10^-277 */
    {UINT64_C(0x5ac2a3a247fffd96), UINT64_C(0x6af502830a0ca9e3)}, /* 10^-278 */
    {UINT64_C(0x489bb61b6ccccadf), UINT64_C(0x08c402026e7087e9)}, /* 10^-279 */
    {UINT64_C(0x742c569247ae1164), UINT64_C(0x746cd003e3e73fdb)}, /* 10^-280 */
    {UINT64_C(0x5cf04541d2f1a783), UINT64_C(0x76bd73364fec3315)}, /* 10^-281 */
    {UINT64_C(0x4a59d101758e1f9c), UINT64_C(0x5efdf5c50cbcf5ab)}, /* 10^-282 */
    {UINT64_C(0x76f61b3588e365c7), UINT64_C(0x4b2fefa1adfb22ab)}, /* 10^-283 */
    {UINT64_C(0x5f2b48f7a0b5eb06), UINT64_C(0x08f3261af195b555)}, /* 10^-284 */
    {UINT64_C(0x4c22a0c61a2b226b), UINT64_C(0x20c284e25ade2aab)}, /* 10^-285 */
    {UINT64_C(0x79d1013cf6ab6a45), UINT64_C(0x1ad0d49d5e304444)}, /* 10^-286 */
    {UINT64_C(0x617400fd9222bb6a), UINT64_C(0x48a7107de4f369d0)}, /* 10^-287 */
    {UINT64_C(0x4df6673141b562bb), UINT64_C(0x53b8d9fe50c2bb0d)}, /* 10^-288 */
    {UINT64_C(0x7cbd71e869223792), UINT64_C(0x52c15cca1ad12b48)}, /* 10^-289 */
    {UINT64_C(0x63cac186ba81c60e), UINT64_C(0x75677d6e7bda8906)}, /* 10^-290 */
    {UINT64_C(0x4fd5679efb9b04d8), UINT64_C(0x5dec645863153a6c)}, /* 10^-291 */
    {UINT64_C(0x7fbbd8fe5f5e6e27), UINT64_C(0x497a3a2704eec3df)}, /* 10^-292 */
};
/* END numtext_table.py */

int kc_numtext_abi(void);
size_t kc_numtext_max(void);
int kc_format_double(double x, char *out);
size_t kc_format_rows(const double *first_column, const double *table, size_t rows, size_t cols,
                      char separator, char row_end, size_t *previous, char *out, size_t capacity);
size_t kc_format_column(const double *values, size_t count, size_t stride, size_t per_line, char separator,
                        char line_end, char *out, size_t capacity);

int kc_numtext_abi(void) { return KC_NUMTEXT_ABI; }

size_t kc_numtext_max(void) { return KC_NUMTEXT_MAX; }

/* The 8 decimal digits of v < 10^8 as ASCII in a little-endian word, most significant first, in
 * registers (SWAR): v splits into two 4-digit halves in 32-bit lanes, each into two 2-digit
 * numbers in 16-bit lanes, each into two digits in bytes, a lane's quotient by multiplying with
 * 10486 / 2^20 (~1/100, exact below 10^4) and 103 / 2^10 (~1/10, exact below 179). A word, not
 * bytes in memory: text built from bytes and read back wider stalls the store forwarding. */
STEP uint64_t digit_word(uint32_t v) {
    uint64_t x = (uint64_t)(v / 10000u) | ((uint64_t)(v % 10000u) << 32);
    uint64_t q = ((x * 10486u) >> 20) & UINT64_C(0x0000007f0000007f);
    x = q | ((x - q * 100u) << 16);
    q = ((x * 103u) >> 10) & UINT64_C(0x000f000f000f000f);
    x = q | ((x - q * 10u) << 8);
    return x | UINT64_C(0x3030303030303030);
}

#if defined(__SSE2__)
/* The same for two numbers at once in SSE2 (half the instructions): each 4-digit quarter in four
 * 16-bit lanes divided by 1000, 100, 10 and 1 (multiplying by 8389 / 2^23, 5243 / 2^19,
 * 13108 / 2^17: exact below 10^4), less ten times its neighbour (R. Giulietti's Java has none of
 * this; the method is Milo Yip's itoa "sse2"). */
STEP void digits16(uint32_t upper, uint32_t lower, uint64_t *a, uint64_t *b) {
    const __m128i x = _mm_set_epi32(0, (int)lower, 0, (int)upper);
    const __m128i high4 = _mm_srli_epi64(_mm_mul_epu32(x, _mm_set1_epi32((int)0xd1b71759u)), 45); /* / 10^4 */
    const __m128i low4 = _mm_sub_epi32(x, _mm_mul_epu32(high4, _mm_set1_epi32(10000)));
    const __m128i quarters = _mm_or_si128(high4, _mm_slli_epi64(low4, 32)); /* abcd, efgh, ABCD, EFGH */
    const __m128i twice = _mm_slli_epi32(_mm_or_si128(quarters, _mm_slli_epi32(quarters, 16)), 2);
    const __m128i divide = _mm_set_epi16(-32768, 13108, 5243, 8389, -32768, 13108, 5243, 8389);
    const __m128i shift = _mm_set_epi16(-32768, 1 << 13, 1 << 11, 1 << 7, -32768, 1 << 13, 1 << 11, 1 << 7);
    const __m128i ten = _mm_set1_epi16(10);
    __m128i v[2];
    v[0] = _mm_shuffle_epi32(twice, _MM_SHUFFLE(1, 1, 0, 0)); /* 4 abcd 4x, 4 efgh 4x */
    v[1] = _mm_shuffle_epi32(twice, _MM_SHUFFLE(3, 3, 2, 2));
    for (int i = 0; i < 2; i++) {
        const __m128i prefixes = _mm_mulhi_epu16(_mm_mulhi_epu16(v[i], divide), shift); /* a, ab, abc, abcd */
        v[i] = _mm_sub_epi16(prefixes, _mm_slli_epi64(_mm_mullo_epi16(prefixes, ten), 16));
    }
    const __m128i digits = _mm_add_epi8(_mm_packus_epi16(v[0], v[1]), _mm_set1_epi8('0'));
    *a = (uint64_t)_mm_cvtsi128_si64(digits);
    *b = (uint64_t)_mm_cvtsi128_si64(_mm_unpackhi_epi64(digits, digits));
}
#else
STEP void digits16(uint32_t upper, uint32_t lower, uint64_t *a, uint64_t *b) {
    *a = digit_word(upper);
    *b = digit_word(lower);
}
#endif

/* floor(q log10(2)), floor(log10(3/4 2^q)), floor(e log2(10)): Giulietti's fixed-point forms, exact
 * far beyond the exponents of a double (|q| <= 1100, |e| <= 330; the table test checks them). */
static int flog10pow2(int q) { return (int)(((int64_t)q * INT64_C(661971961083)) >> 41); }
static int flog10_three_quarters_pow2(int q) {
    return (int)(((int64_t)q * INT64_C(661971961083) - INT64_C(274743187321)) >> 41);
}
static int flog2pow10(int e) { return (int)(((int64_t)e * INT64_C(913124641741)) >> 38); }

/* floor(g cp / 2^127), its lowest bit set when the product's dropped bits are not all zero (g = g1
 * 2^63 + g0: the bits below g0 cp's upper half are dropped too; the paper shows it is enough). */
STEP uint64_t rop(uint64_t g1, uint64_t g0, uint64_t cp) {
    u128 x = (u128)g0 * cp;
    u128 y = (u128)g1 * cp;
    uint64_t z = ((uint64_t)y >> 1) + (uint64_t)(x >> 64);
    uint64_t vbp = (uint64_t)(y >> 64) + (z >> 63);
    return vbp | (((z & MASK63) + MASK63) >> 63);
}

/* The shortest decimal f 10^e in the rounding interval of c 2^q (of those the nearest, ties even),
 * the value being c 2^q 10^dk; returns f (it may end in zeros), e in *exponent. */
STEP uint64_t shortest(uint64_t c, int q, int dk, int *exponent) {
    uint64_t out = c & 1u; /* an odd significand's interval excludes its ends (round half to even) */
    uint64_t cb = c << 2;
    uint64_t cbr = cb + 2;
    /* a power of two (not the smallest subnormal exponent): the gap below is half the gap above */
    uint64_t irregular = (c == C_MIN) & (q != Q_MIN);
    uint64_t cbl = cb - 2 + irregular;
    int k = irregular ? flog10_three_quarters_pow2(q) : flog10pow2(q);
    int h = q + flog2pow10(-k) + 2;
    const uint64_t *g = G[k - K_MIN];
    uint64_t vb = rop(g[0], g[1], cb << h);
    uint64_t vbl = rop(g[0], g[1], cbl << h);
    uint64_t vbr = rop(g[0], g[1], cbr << h);
    uint64_t s = vb >> 2; /* floor(x 10^-k) */
    *exponent = k + dk;
    /* Which of the candidates is taken is as good as random from one value to the next: chosen by
     * arithmetic, not branches (half of them would be mispredicted). A multiple of 10^(k+1) in the
     * interval (one digit fewer; at most one fits, sp10 or tp10) wins; else u = s or w = t = s + 1
     * when only one is in it, else the nearer to x (vb is 4 x 10^-k with a sticky bit), a tie to the
     * even one. */
    uint64_t sp10 = s / 10 * 10;
    uint64_t upin = vbl + out <= sp10 << 2;
    uint64_t wpin = ((sp10 + 10) << 2) + out <= vbr;
    uint64_t shorter = (upin ^ wpin) & (s >= 10);
    uint64_t uin = vbl + out <= s << 2;
    uint64_t win = ((s + 1) << 2) + out <= vbr;
    int64_t cmp = (int64_t)(vb - ((2 * s + 1) << 1)); /* > 0: x nearer to t; 0: a tie */
    uint64_t nearer_t = cmp + (int64_t)(s & 1u) > 0;   /* a tie to the even one */
    uint64_t take_t = win & ((uin ^ 1u) | nearer_t);
    uint64_t mask = 0 - shorter;
    return ((sp10 + 10 * wpin) & mask) | ((s + take_t) & ~mask);
}

static const uint64_t POW10[18] = {
    UINT64_C(1), UINT64_C(10), UINT64_C(100), UINT64_C(1000), UINT64_C(10000), UINT64_C(100000),
    UINT64_C(1000000), UINT64_C(10000000), UINT64_C(100000000), UINT64_C(1000000000),
    UINT64_C(10000000000), UINT64_C(100000000000), UINT64_C(1000000000000), UINT64_C(10000000000000),
    UINT64_C(100000000000000), UINT64_C(1000000000000000), UINT64_C(10000000000000000),
    UINT64_C(100000000000000000),
};

/* How many of a word's 8 digits (digit_word) are trailing zeros: its top bytes that are '0'. */
STEP int trailing_zeros(uint64_t word) {
    uint64_t zeros = word ^ UINT64_C(0x3030303030303030); /* a '0' is a zero byte */
    return zeros == 0 ? 8 : __builtin_clzll(zeros) >> 3;
}

static void put8(char *p, uint64_t word) { memcpy(p, &word, 8); }

/* f 10^e as text (1 <= f < 10^17) in repr's layout, after a '-' when negative. Every byte goes to
 * out by stores of fixed sizes from registers, within KC_NUMTEXT_MAX bytes; returns the length. */
STEP int layout(char *out, int negative, uint64_t f, int e) {
    int bits = 63 - __builtin_clzll(f);
    int n = ((bits * 1233) >> 12) + 1; /* 1233 / 2^12 ~ log10(2): the digits of f, or one fewer */
    n += f >= POW10[n];
    uint64_t d = f * POW10[17 - n]; /* 17 digits d0.d1..d16 (d0 > 0), maybe ending in zeros */
    int ex = e + n - 1;             /* x = d0.d1..d16 10^ex */
    uint32_t high = (uint32_t)(d / 100000000u); /* d0..d8 */
    uint32_t lower = (uint32_t)(d % 100000000u);
    int lead = (int)(high / 100000000u) + '0';
    uint32_t upper = high % 100000000u;
    uint64_t a, b;
    digits16(upper, lower, &a, &b); /* d1..d8, d9..d16 */
    int tz = trailing_zeros(b);
    if (tz == 8) tz += trailing_zeros(a);
    int nd = 17 - (tz == 16 ? 16 : tz); /* significant digits, d0 included */
    out[0] = '-';
    char *p = out + negative;
    if (ex >= 0 && ex < 16) { /* d0..d(ex), the point, the rest if any: the point put into a or b */
        int in_b = ex >= 8;
        int shift = 8 * (ex & 7);
        uint64_t word = in_b ? b : a;
        uint64_t below = (UINT64_C(1) << shift) - 1; /* the digits before the point */
        uint64_t pointed = (word & below) | ((uint64_t)'.' << shift) | ((word & ~below) << 8);
        p[0] = (char)lead;
        put8(p + 1, in_b ? a : pointed);
        put8(p + 9, in_b ? pointed : (b << 8) | (a >> 56)); /* d8 moves over from a */
        p[17] = (char)(b >> 56); /* d16, pushed out of the 16 bytes by the point */
        return (int)(p - out) + (nd > ex + 1 ? nd + 1 : ex + 1);
    }
    if (ex < 0 && ex >= -4) { /* "0.", -ex - 1 zeros, the digits */
        put8(p, UINT64_C(0x3030303030302e30)); /* "0.000000" */
        p += 1 - ex;
        p[0] = (char)lead;
        put8(p + 1, a);
        put8(p + 9, b);
        return (int)(p - out) + nd;
    }
    p[0] = (char)lead; /* d0.d1..e+XX */
    p[1] = '.';
    put8(p + 2, a);
    put8(p + 10, b);
    p += nd > 1 ? nd + 1 : 1;
    int ae = ex < 0 ? -ex : ex;
    int hundreds = ae / 100;
    int tens = ae / 10 % 10;
    uint64_t word = (uint64_t)'e' | (uint64_t)(ex < 0 ? '-' : '+') << 8;
    int len = 4 + (hundreds > 0);
    uint64_t two = (uint64_t)(tens + '0') | (uint64_t)(ae % 10 + '0') << 8;
    word |= hundreds > 0 ? ((uint64_t)(hundreds + '0') << 16) | two << 24 : two << 16;
    put8(p, word);
    return (int)(p - out) + len;
}

/* x as text into out (at least KC_NUMTEXT_MAX bytes); returns its length. */
STEP int format_value(double x, char *out) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    int negative = (int)(bits >> 63);
    int biased = (int)((bits >> 52) & 0x7ffu);
    uint64_t c = bits & (C_MIN - 1);
    if (biased == 0x7ff) {
        if (c != 0) {
            memcpy(out, "nan", 3);
            return 3;
        }
        memcpy(out, negative ? "-inf" : "inf", 4);
        return 3 + negative;
    }
    int q = Q_MIN;
    int dk = 0;
    if (biased != 0) {
        c |= C_MIN;
        q = biased - 1075;
    } else if (c == 0) { /* constant channels are often zero */
        memcpy(out, "-0", 2);
        out[negative] = '0';
        return 1 + negative;
    } else if (c < C_TINY) { /* 5e-324, 1e-323: ten times, then a tenth */
        c *= 10;
        dk = -1;
    }
    int e;
    uint64_t f = shortest(c, q, dk, &e);
    return layout(out, negative, f, e);
}

/* x as text into out (at least KC_NUMTEXT_MAX bytes); returns its length (no terminating NUL). */
int kc_format_double(double x, char *out) { return format_value(x, out); }

/* Rows of text: first_column[i] (when not NULL), then table[i * cols .. i * cols + cols - 1] (C order),
 * separated by `separator` and ended by `row_end` (',' and '\n' for CSV). `previous` (NULL: none)
 * holds 2 * cols entries: where each table column's text of the row before starts in `out` and its
 * length; a value with the bits of the one above it is copied from there (from the second row of a
 * call on: the first row of each call is formatted whole). Returns the bytes written, or (size_t)-1
 * when capacity is below rows * (cols + 1) * KC_NUMTEXT_MAX (nothing is written then). */
size_t kc_format_rows(const double *first_column, const double *table, size_t rows, size_t cols,
                      char separator, char row_end, size_t *previous, char *out, size_t capacity) {
    size_t per_row = cols + (first_column != NULL ? 1u : 0u);
    if (per_row == 0 || (rows != 0 && capacity / rows / per_row < KC_NUMTEXT_MAX)) return (size_t)-1;
    char *p = out;
    for (size_t i = 0; i < rows; i++) {
        const double *row = table + i * cols;
        if (first_column != NULL) {
            p += format_value(first_column[i], p);
            *p++ = separator;
        }
        if (previous != NULL && i > 0) {
            for (size_t j = 0; j < cols; j++) {
                size_t start = (size_t)(p - out);
                size_t len;
                uint64_t bits, above;
                memcpy(&bits, row + j, sizeof bits);
                memcpy(&above, row + j - cols, sizeof above);
                if (bits == above) { /* same bits: same text (-0 and nan included) */
                    len = previous[2 * j + 1];
                    memcpy(p, out + previous[2 * j], len);
                } else {
                    len = (size_t)format_value(row[j], p);
                }
                previous[2 * j] = start;
                previous[2 * j + 1] = len;
                p += len;
                *p++ = separator;
            }
        } else {
            for (size_t j = 0; j < cols; j++) {
                size_t len = (size_t)format_value(row[j], p);
                if (previous != NULL) {
                    previous[2 * j] = (size_t)(p - out);
                    previous[2 * j + 1] = len;
                }
                p += len;
                *p++ = separator;
            }
        }
        p[-1] = row_end;
    }
    return (size_t)(p - out);
}

/* One column of a table as text: values[0], values[stride], ... (count values), `per_line` a line,
 * separated by `separator`, lines ended by `line_end` (none after the last value): a channel's samples
 * in the XML result file. A value with the bits of the one before it (a constant channel, a held
 * segment) is copied from that one's text. Returns the bytes written, or (size_t)-1 when capacity is
 * below count * KC_NUMTEXT_MAX or per_line is 0 (nothing is written then). */
size_t kc_format_column(const double *values, size_t count, size_t stride, size_t per_line, char separator,
                        char line_end, char *out, size_t capacity) {
    if (per_line == 0 || capacity / KC_NUMTEXT_MAX < count) return (size_t)-1;
    char *p = out;
    const char *last = out;
    size_t last_len = 0;
    uint64_t last_bits = 0;
    for (size_t i = 0; i < count; i++) {
        double x = values[i * stride];
        uint64_t bits;
        memcpy(&bits, &x, sizeof bits);
        if (i > 0) *p++ = (i % per_line == 0) ? line_end : separator;
        if (i > 0 && bits == last_bits) { /* same bits: same text (-0 and nan included) */
            memcpy(p, last, last_len);
        } else {
            last_len = (size_t)format_value(x, p);
            last_bits = bits;
        }
        last = p;
        p += last_len;
    }
    return (size_t)(p - out);
}
