// The K nearest points of a group for many queries at once: the pollination environment's
// observations (python/fwmav_swarm/envs/observations.py), whose flower rows hold each vehicle's
// nearest flowers of its own copy and whose vehicle rows hold its nearest live other vehicles.
// All pairs of a group are compared (a group is one copy: tens to a few hundred points), which for
// these sizes beats a k-d tree's per-query overhead; the order is fixed, ties included.
#pragma once

#include <cstdint>

namespace fwmav {

// For each query row r of n_rows: the candidates start[r] + j, j in 0..count-1, of points (3 per row,
// row-major), without j == self[r] (self may be null) and without points whose point_ok is 0
// (point_ok: one flag per point row, may be null), ordered by
//   1. prefer[r * count + j] != 0 first (prefer may be null: no preference),
//   2. squared distance to query[r] (3 per row), nearest first,
//   3. j,
// and the first min(k, limit[r]) of them (limit may be null: k) written to idx[r * k + ...] as j
// (-1 after the last). Independent per row, so a row's result does not depend on the others.
void nearest_in_groups(int n_rows, const double* query, const double* points, const std::int64_t* start, int count,
                       const std::int64_t* self, const std::uint8_t* point_ok, const std::uint8_t* prefer,
                       const std::int64_t* limit, int k, std::int64_t* idx);

}  // namespace fwmav

#include <vector>

namespace fwmav {

// The pairs of points closer than a contact distance within each group (the task model's vehicle
// contacts, python/fwmav_swarm/pollination/task.py): rows a < b of points (n rows, 3 per row) with
// group[a] == group[b] (rows sorted by group: one copy of the vectorised env after another) whose
// squared distance, summed x, y, z in that order, is at most r2 [m^2], as scipy's
// cKDTree.query_pairs compares them (neighbours_pairs.cpp is compiled without fused
// multiply-adds). Returned flat (a0, b0, a1, b1, ...) in row order.
std::vector<std::int64_t> close_pairs(int n, const double* points, const std::int64_t* group, double r2);

}  // namespace fwmav

namespace fwmav {

// TaskModel.useful_flowers (python/fwmav_swarm/pollination/task.py) for the pairs (vehicle row r,
// flower idx[r * K + c] of its own copy, local index; idx null: every flower 0..K-1): a visit now
// would do some good. The flower is not pollinated, the vehicle is not latched at it, and the
// vehicle either carries pollen of the flower's species from another flower (a delivery) or none of
// that species while the flower has pollen left and the vehicle has room (a pickup). Per vehicle row:
// load, load_mixed, load_source (rows, S) of each species, latched, dwell_flower, room, fbase (the
// copy's first flower); per flower (all copies): species, pollinated, pollen. out (rows, K) 0/1.
void useful_flowers(int n_rows, int K, int S, const std::int64_t* idx, const std::int64_t* fbase, const double* load,
                    const std::uint8_t* load_mixed, const std::int64_t* load_source, const std::uint8_t* latched,
                    const std::int64_t* dwell_flower, const std::uint8_t* room, const std::int64_t* species,
                    const std::uint8_t* pollinated, const double* pollen, std::uint8_t* out);

}  // namespace fwmav

namespace fwmav {

// TaskModel._nearest_useful_distance (the approach reward): for each row r of pos (3 per row), the
// distance [m] to the nearest of the points fbase[r] + j (j in 0..count-1, 3 per point) with
// useful[r * count + j] != 0, NaN where none is useful or a distance is NaN; the squared distances
// summed x, y, z in order, without fused multiply-adds (neighbours_pairs.cpp), so the result is
// NumPy's np.linalg.norm(...).min() bit for bit (the square root is monotone).
void nearest_useful_distance(int n_rows, const double* pos, const double* points, const std::int64_t* fbase,
                             int count, const std::uint8_t* useful, double* out);

}  // namespace fwmav

namespace fwmav {

// TaskModel.flowers_at (python/fwmav_swarm/pollination/task.py): for each vehicle row r with mask[r] (mask
// may be null: all rows), of the flowers of its own copy (fbase[r] + j, j in 0..count-1) whose visit zone
// holds the vehicle (horizontal distance <= radius[f] and |z - (z_top[f] + hover)| <= vertical_tolerance)
// the nearest horizontally (ties: the lower j); at[r] = its j, -1 for none (also for rows masked out or at
// non-finite positions). Only the flowers within cut [m] in x are looked at (cut >= every radius): each
// copy's flowers sorted by x, x_order[fbase[r] + i] the j of its i-th and x_sorted its x. Distances
// summed x then y without fused multiply-adds and the square root taken as NumPy takes it
// (neighbours_pairs.cpp), so the zone test is NumPy's bit for bit. flower_pos: (flowers, 3) [m] tops.
void flowers_at(int n_rows, const double* pos, const std::uint8_t* mask, const double* flower_pos, const double* radius,
                const std::int64_t* fbase, int count, const std::int64_t* x_order, const double* x_sorted, double cut,
                double hover, double vertical_tolerance, std::int64_t* at);

// The flower rows of the observations (python/fwmav_swarm/envs/observations.py, ObservationBuilder._flowers):
// for each vehicle row r and slot c < k, flower f = fbase[r] + idx[r * k + c] (idx from nearest_in_groups):
// visit point minus position (3) [m], present 1, pollinated 0/1, pollen[f] / max(capacity[f], 1e-9),
// useful[r * k + c] 0/1, then the one-hot species (S). out: (rows, slots, 7 + S), slots >= k; the slots
// from k on are left as they are (zeros from the caller).
void flower_rows(int n_rows, int k, int slots, int S, const std::int64_t* idx, const std::int64_t* fbase,
                 const double* visit_points, const double* pos, const std::uint8_t* pollinated, const double* pollen,
                 const double* capacity, const std::uint8_t* useful, const std::int64_t* species, double* out);

// The vehicle rows of the observations (observations.py, _vehicle_blocks): for each row r of E x N agents and
// slot c < k with j = nb[r * k + c] >= 0 (nearest_in_groups' result; -1: none), the other agent
// g = start[r] + j: pos[g] - pos[r] (3) [m], vel[g] - vel[r] (3) [m/s], present 1. out: (rows, slots, 7),
// slots >= k; the entries of absent neighbours and of the slots from k on are left as they are (zeros).
void neighbour_rows(int n_rows, int k, int slots, const std::int64_t* nb, const std::int64_t* start, const double* pos,
                    const double* vel, double* out);

}  // namespace fwmav
