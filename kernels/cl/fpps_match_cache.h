/* ---- Match cache: one grid search reused, exactly, while a point moves a little ----
 * A search from anchor a also keeps the targets nearest to a: all of those
 * within a collection radius R, or the FPPS_CACHE nearest when there are
 * more. Every target not kept is then at least b from a (b = R, or the
 * distance of the nearest one dropped). Once the point has moved to s,
 * m = |s - a| away, a target not kept is at least b - m from s (triangle
 * inequality): when the nearest kept target, or the max distance, is closer
 * than that, the kept ones hold the exact nearest (ties: the same key order
 * as the grid scan) and no search is needed. In ICP, whose steps shrink as
 * it converges, most points stay certified for many iterations.
 * The comparison carries a relative margin (FPPS_CACHE_MARGIN) far above
 * float round-off, so a certificate never depends on a rounding. */
#ifndef FPPS_MATCH_CACHE_H
#define FPPS_MATCH_CACHE_H
#include "fpps_grid_search.h"

#ifndef FPPS_CACHE
#define FPPS_CACHE 8 /* targets kept per source point */
#endif
/* Per source point: floats anchor xyz, b (less the margin), the point's
 * last position xyz and one spare, then x[], y[], z[] of the kept targets;
 * ints their count (-1: no cache, -2: no last position either), then their
 * sorted indices. */
#define FPPS_CACHE_FLOATS (8 + 3 * FPPS_CACHE)
#define FPPS_CACHE_INTS (1 + FPPS_CACHE)
#define FPPS_CACHE_MARGIN 1e-5f

/* Checks the cache of a point now at s: 1 when it certainly holds the
 * point's nearest target within max_d2 (then in *best, a sorted index, and
 * *best_d2), 0 when a search is needed. Kept targets are in ascending
 * original order, so the first of equally near ones is the lowest index. */
FPPS_SPAN_FN int fpps_cache_nearest(const float* s, FPPS_GLOBAL const float* cf, FPPS_GLOBAL const int* ci,
                                    float max_d2, int* best, float* best_d2) {
  const int count = ci[0];
  FPPS_GLOBAL const float* kx = cf + 8;
  FPPS_GLOBAL const float* ky = kx + FPPS_CACHE;
  FPPS_GLOBAL const float* kz = ky + FPPS_CACHE;
  const float sx = s[0], sy = s[1], sz = s[2];
  /* Every slot's distance bits (non-negative floats order as their bits;
   * the empty slots' infinite), then the least and its first slot: three
   * fixed-length loops that vectorise, no chain of compares slot to slot. */
  fpps_u32 bits[FPPS_CACHE];
  for (int j = 0; j < FPPS_CACHE; ++j) {
    const float dx = sx - kx[j], dy = sy - ky[j], dz = sz - kz[j];
    const fpps_u32 v = FPPS_FLOAT_BITS(dx * dx + dy * dy + dz * dz); /* as fpps_distance2 */
    bits[j] = j < count ? v : 0x7f800000u;
  }
  fpps_u32 least = 0x7f800000u;
  for (int j = 0; j < FPPS_CACHE; ++j) least = bits[j] < least ? bits[j] : least;
  int at = 0;
  for (int j = FPPS_CACHE - 1; j >= 0; --j) at = bits[j] == least ? j : at;
  const float d2 = FPPS_BITS_FLOAT(least);
  const float reach2 = d2 < max_d2 ? d2 : max_d2;
  const float m = FPPS_SQRT(fpps_distance2(s, cf[0], cf[1], cf[2]));
  /* (the absolute term keeps the bound clear of underflow near zero) */
  if (!((FPPS_SQRT(reach2) + m) * (1.0f + FPPS_CACHE_MARGIN) + 1e-18f < cf[3])) return 0;
  *best = count ? ci[1 + at] : FPPS_NO_INDEX;
  *best_d2 = d2;
  return 1;
}

/* The targets gathered while collecting: keys (distance bits, original
 * index) and sorted indices, up to twice FPPS_CACHE before the nearest
 * FPPS_CACHE are kept, and the bits of b^2 (every target dropped, or never
 * gathered, is at least that far). */
typedef struct {
  fpps_u64 key[2 * FPPS_CACHE];
  int at[2 * FPPS_CACHE];
  int count;
  fpps_u32 bound;
} fpps_keeper;

/* Sorts the gathered targets by key, or by original index alone (the keys'
 * low words); insertion, as there are at most 2 * FPPS_CACHE of them. */
FPPS_FN void fpps_keeper_sort(fpps_keeper* k, int by_original) {
  const fpps_u64 mask = by_original ? 0xffffffffUL : ~(fpps_u64)0;
  for (int i = 1; i < k->count; ++i) {
    const fpps_u64 key = k->key[i];
    const int at = k->at[i];
    int j = i;
    for (; j > 0 && (k->key[j - 1] & mask) > (key & mask); --j) {
      k->key[j] = k->key[j - 1];
      k->at[j] = k->at[j - 1];
    }
    k->key[j] = key;
    k->at[j] = at;
  }
}

/* Keeps the FPPS_CACHE nearest gathered targets (by key; all, unsorted, if
 * there are no more than that). */
FPPS_FN void fpps_keep_nearest(fpps_keeper* k) {
  if (k->count <= FPPS_CACHE) return;
  fpps_keeper_sort(k, 0);
  const fpps_u32 bits = (fpps_u32)(k->key[FPPS_CACHE] >> 32);
  k->bound = bits < k->bound ? bits : k->bound;
  k->count = FPPS_CACHE;
}

/* Gathers the targets of [begin, end) within the bound, FPPS_GATHER at a
 * time: their distances first (a loop that vectorises), then, only where
 * one is within the bound, those that are; the count and bound in locals,
 * as k's arrays may alias the grid's. */
#define FPPS_GATHER 16
FPPS_SPAN_FN void fpps_keep_span(const float* s, const fpps_grid* g, fpps_u32 begin, fpps_u32 end, fpps_keeper* k) {
  const float sx = s[0], sy = s[1], sz = s[2];
  int count = k->count;
  fpps_u32 bound = k->bound;
  for (fpps_u32 base = begin; base < end; base += FPPS_GATHER) {
    const int n = end - base < FPPS_GATHER ? (int)(end - base) : FPPS_GATHER;
    FPPS_GLOBAL const float* rx = g->tx + base;
    FPPS_GLOBAL const float* ry = g->ty + base;
    FPPS_GLOBAL const float* rz = g->tz + base;
    fpps_u32 bits[FPPS_GATHER];
    int within = 0;
    for (int j = 0; j < n; ++j) {
      const float dx = sx - rx[j], dy = sy - ry[j], dz = sz - rz[j];
      bits[j] = FPPS_FLOAT_BITS(dx * dx + dy * dy + dz * dz); /* as fpps_distance2 */
      within += bits[j] <= bound;
    }
    if (!within) continue;
    for (int j = 0; j < n; ++j) {
      k->key[count] = ((fpps_u64)bits[j] << 32) | (fpps_u32)g->original[base + j];
      k->at[count] = (int)(base + j);
      count += bits[j] <= bound ? 1 : 0;
      if (count == 2 * FPPS_CACHE) {
        k->count = count;
        fpps_keep_nearest(k);
        count = k->count;
        bound = k->bound;
      }
    }
  }
  k->count = count;
}

/* Collects the targets nearest to s within sqrt(r2) (r2 at most the max
 * squared distance the grid's reach spans) into a new cache for s, and
 * reports the nearest of them (FPPS_NO_INDEX when none is that near).
 * `scanned`, when not null, counts the candidates examined. */
FPPS_FN void fpps_cache_collect(const float* s, const fpps_grid* g, int reach, float r2, FPPS_GLOBAL float* cf,
                                FPPS_GLOBAL int* ci, int* best, float* best_d2, fpps_u32* scanned) {
  int c[3], box[4];
  float lo[3], hi[3];
  fpps_keeper k;
  k.count = 0;
  k.bound = FPPS_FLOAT_BITS(r2);
  fpps_locate(s, g, c, lo, hi);
  fpps_row_box(s, g, c, r2, reach, box);
  for (int row = -1; row < (box[1] - box[0] + 1) * (box[3] - box[2] + 1); ++row) {
    /* The own row first, then the others: the bound shrinks sooner. */
    const int iy = row < 0 ? c[1] : box[0] + row % (box[1] - box[0] + 1);
    const int iz = row < 0 ? c[2] : box[2] + row / (box[1] - box[0] + 1);
    if (row >= 0 && iy == c[1] && iz == c[2]) continue;
    int x0, x1;
    const float limit = FPPS_BITS_FLOAT(k.bound); /* shrinks each time the keeper fills */
    if (!fpps_row_reach(s, g, c, lo, hi, iy - c[1], iz - c[2], limit, reach, &x0, &x1)) continue;
    for (int block = x0 >> FPPS_SEGMENT_BITS; block <= x1 >> FPPS_SEGMENT_BITS; ++block) {
      fpps_u32 begin, end;
      fpps_segment_span(g, iy, iz, block, x0, x1, &begin, &end);
      if (scanned) *scanned += end - begin;
      fpps_keep_span(s, g, begin, end, &k);
    }
  }
  fpps_keep_nearest(&k);
  fpps_keeper_sort(&k, 1); /* kept in ascending original order: ties go to the first */
  int nearest = 0;         /* the least key */
  for (int j = 1; j < k.count; ++j) nearest = k.key[j] < k.key[nearest] ? j : nearest;
  *best = k.count ? k.at[nearest] : FPPS_NO_INDEX;
  *best_d2 = k.count ? FPPS_BITS_FLOAT((fpps_u32)(k.key[nearest] >> 32)) : INFINITY;
  for (int a = 0; a < 3; ++a) cf[a] = s[a];
  cf[3] = FPPS_SQRT(FPPS_BITS_FLOAT(k.bound)) * (1.0f - FPPS_CACHE_MARGIN);
  ci[0] = k.count;
  for (int j = 0; j < FPPS_CACHE; ++j) { /* empty slots too: fpps_cache_nearest reads every one */
    const int at = j < k.count ? k.at[j] : 0;
    cf[8 + j] = g->tx[at];
    cf[8 + FPPS_CACHE + j] = g->ty[at];
    cf[8 + 2 * FPPS_CACHE + j] = g->tz[at];
    ci[1 + j] = at;
  }
}

/* The nearest target to s within max_d2, as fpps_grid_nearest finds it:
 * from the point's cache (cf, ci) when that certifies it, else by a search.
 * A cache is renewed only for a point whose last step was short enough for
 * one to last (under FPPS_CACHE_MAX_STEP of the max distance), collecting
 * FPPS_CACHE_GROWTH steps beyond its previous match (hint) when that is in
 * range, else beyond what a search finds (none if nothing is in range).
 * Returns how it answered: FPPS_BY_CACHE, or FPPS_BY_SEARCH and/or
 * FPPS_BY_COLLECT (bits); `scanned`, when not null, counts the candidates
 * examined. */
#define FPPS_BY_CACHE 1
#define FPPS_BY_SEARCH 2
#define FPPS_BY_COLLECT 4
#ifndef FPPS_CACHE_MAX_STEP
#define FPPS_CACHE_MAX_STEP 0.03f
#endif
#ifndef FPPS_CACHE_GROWTH
#define FPPS_CACHE_GROWTH 3.0f
#endif
FPPS_FN int fpps_cached_nearest(const float* s, const fpps_grid* g, int reach, float max_d2, int hint,
                                FPPS_GLOBAL float* cf, FPPS_GLOBAL int* ci, int* best, float* best_d2,
                                fpps_u32* scanned) {
  const float step = ci[0] == -2 ? INFINITY : FPPS_SQRT(fpps_distance2(s, cf[4], cf[5], cf[6]));
  for (int a = 0; a < 3; ++a) cf[4 + a] = s[a];
  if (ci[0] >= 0 && fpps_cache_nearest(s, cf, ci, max_d2, best, best_d2)) return FPPS_BY_CACHE;
  const int slow = step < FPPS_CACHE_MAX_STEP * FPPS_SQRT(max_d2);
  float d = hint == FPPS_NO_INDEX ? INFINITY : fpps_distance2(s, g->tx[hint], g->ty[hint], g->tz[hint]);
  int how = 0;
  if (!slow || !(d <= max_d2)) { /* a search first: no cache would last, or no match bounds one yet */
    fpps_grid_nearest(s, g, reach, max_d2, hint, best, best_d2, scanned);
    d = *best_d2;
    how = FPPS_BY_SEARCH;
    if (!slow || !(d <= max_d2)) {
      ci[0] = -1;
      return how;
    }
  }
  const float root = FPPS_SQRT(d) + FPPS_CACHE_GROWTH * step;
  float r2 = root * root;
  r2 = r2 > d ? r2 : d; /* never below the match already known */
  r2 = r2 < max_d2 ? r2 : max_d2;
  fpps_cache_collect(s, g, reach, r2, cf, ci, best, best_d2, scanned);
  return how | FPPS_BY_COLLECT;
}

#endif /* FPPS_MATCH_CACHE_H */
