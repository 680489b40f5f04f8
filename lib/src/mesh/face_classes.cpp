#include "face_classes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "turnstyle/mesh/validate.h"

namespace turnstyle::detail {
namespace {

/// A set of sorted vertex triples: open addressing over at least twice as many slots as
/// triples inserted (no allocation per face).
class TripleSet {
 public:
  explicit TripleSet(std::size_t capacity) {
    std::size_t slots = 16;
    while (slots < 2 * capacity) slots *= 2;
    slots_.assign(slots, {-1, -1, -1});
  }
  /// Whether `t` (its entries ≥ 0) was not in the set; it is afterwards.
  bool insert(const std::array<std::int32_t, 3>& t) {
    std::uint64_t h = 1469598103934665603ULL;
    for (auto v : t) {
      h ^= static_cast<std::uint32_t>(v);
      h *= 1099511628211ULL;
    }
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t s = (h ^ (h >> 29)) & mask;; s = (s + 1) & mask) {
      if (slots_[s][0] < 0) {
        slots_[s] = t;
        return true;
      }
      if (slots_[s] == t) return false;
    }
  }

 private:
  std::vector<std::array<std::int32_t, 3>> slots_;
};

}  // namespace

std::vector<FaceClass> classify_faces(const Mesh& mesh) {
  const Eigen::Index n = mesh.num_vertices();
  const Eigen::Index m = mesh.num_faces();
  std::vector<std::uint8_t> finite(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) finite[i] = mesh.positions.row(i).allFinite() ? 1 : 0;

  std::vector<FaceClass> classes(static_cast<std::size_t>(m), FaceClass::kValid);
  TripleSet seen(static_cast<std::size_t>(m));
  for (Eigen::Index f = 0; f < m; ++f) {
    const std::int32_t a = mesh.triangles(f, 0), b = mesh.triangles(f, 1), c = mesh.triangles(f, 2);
    if (a < 0 || b < 0 || c < 0 || a >= n || b >= n || c >= n) {
      classes[f] = FaceClass::kOutOfRange;
      continue;
    }
    if (a == b || b == c || a == c) {
      classes[f] = FaceClass::kRepeatedIndex;
      continue;
    }
    if (!finite[a] || !finite[b] || !finite[c]) {
      classes[f] = FaceClass::kNonFinite;
      continue;
    }
    std::array<std::int32_t, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    if (!seen.insert(key)) {
      classes[f] = FaceClass::kDuplicate;
      continue;
    }
    const Eigen::Vector3d pa = mesh.positions.row(a), pb = mesh.positions.row(b),
                          pc = mesh.positions.row(c);
    const double longest2 =
        std::max({(pb - pa).squaredNorm(), (pc - pb).squaredNorm(), (pa - pc).squaredNorm()});
    const double twice_area = (pb - pa).cross(pc - pa).norm();
    if (twice_area <= kDegenerateRelativeArea * longest2) classes[f] = FaceClass::kZeroArea;
  }
  return classes;
}

}  // namespace turnstyle::detail
