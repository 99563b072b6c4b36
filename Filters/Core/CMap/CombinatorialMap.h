// A 3D combinatorial map (Lienhardt's n-maps, as in CGAL's Combinatorial_map<3>): darts and the
// permutations beta1 (beta0 its inverse), and the involutions beta2 and beta3, with marks, cell
// orbits, sew/unsew and an invariant checker after CGAL's is_valid(). Plain C++17, no VTK.
//
// Conventions (for a map embedded in an image's intervoxel grid, as MinimalMap builds it):
//   - a dart is an oriented edge-end of one face seen from one volume; it starts at vertex(d);
//   - beta1(d): next dart of the same face, same volume (beta0 the previous one);
//   - beta2(d): the dart of the same edge in the adjacent face of the same volume (opposite
//     orientation); beta3(d): the dart of the same edge and face in the other volume (opposite
//     orientation). Maps here are closed: beta2 and beta3 are never free once built;
//   - cells as orbits: vertex <beta1 beta2, beta1 beta3, beta2 beta3> (and inverses), edge
//     <beta2, beta3>, face <beta1, beta3>, volume <beta1, beta2>;
//   - attributes per dart: vertex (the pointel index of its origin), region (the region id of
//     its volume) and face (the face id; faces merge through a union-find in the segmenter).
#ifndef voxx_CombinatorialMap_h
#define voxx_CombinatorialMap_h

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace voxx
{

using Dart = std::uint32_t;
constexpr Dart kNullDart = 0xFFFFFFFFu;

class CombinatorialMap3
{
public:
  static constexpr int kNumberOfMarks = 6; // marks 0..5; bit 7 of the flags means "free dart"

  // ---- darts ----
  Dart create_dart();
  // Erases a dart that no beta of a live dart points to any more (checked in debug tests by
  // is_valid()). Its slot is reused by a later create_dart().
  void erase_dart(Dart d);
  bool is_alive(Dart d) const { return d < darts_.size() && !(flags_[d] & kFreeBit); }
  std::size_t number_of_darts() const { return darts_.size() - freeList_.size(); }
  // One past the largest dart index ever used (iterate 0..capacity() and skip !is_alive).
  std::size_t capacity() const { return darts_.size(); }
  void reserve(std::size_t n);
  void clear();

  // ---- betas ----
  Dart beta(int i, Dart d) const { return darts_[d].beta[i]; }
  Dart beta0(Dart d) const { return darts_[d].beta[0]; }
  Dart beta1(Dart d) const { return darts_[d].beta[1]; }
  Dart beta2(Dart d) const { return darts_[d].beta[2]; }
  Dart beta3(Dart d) const { return darts_[d].beta[3]; }
  bool is_free(int i, Dart d) const { return darts_[d].beta[i] == kNullDart; }

  // Low-level links (no orbit propagation): beta1(a) = b and beta0(b) = a; for i = 2, 3
  // beta_i(a) = b and beta_i(b) = a.
  void link_beta1(Dart a, Dart b);
  void link_beta(int i, Dart a, Dart b);
  void unlink_beta(int i, Dart a); // frees beta_i of a (and of its partner)

  // CGAL-style sews (CGAL's sew<i> links the orbit <beta_j : |i - j| >= 2> of a with that of
  // b): sew1(a, b) = link_beta1; sew2 links a and b only (in 3D no beta_j qualifies); sew3
  // 3-sews the whole face of a to the face of b (a with b, beta1(a) with beta0(b), ...). The
  // sews return false and change nothing when a dart concerned is already sewn or the faces
  // differ in length.
  void sew1(Dart a, Dart b) { link_beta1(a, b); }
  bool sew2(Dart a, Dart b);
  bool sew3(Dart a, Dart b);
  void unsew(int i, Dart a) { unlink_beta(i, a); }

  // ---- attributes ----
  std::uint32_t vertex(Dart d) const { return darts_[d].vertex; }
  std::int32_t region(Dart d) const { return darts_[d].region; }
  std::int32_t face(Dart d) const { return darts_[d].face; }
  void set_vertex(Dart d, std::uint32_t v) { darts_[d].vertex = v; }
  void set_region(Dart d, std::int32_t r) { darts_[d].region = r; }
  void set_face(Dart d, std::int32_t f) { darts_[d].face = f; }

  // ---- marks ----
  // reserve_mark returns -1 when all marks are taken. A mark must be clear on every dart when it
  // is freed (unmark the darts marked, or unmark_all); free_mark does not scan the darts.
  int reserve_mark();
  void free_mark(int m);
  bool is_marked(Dart d, int m) const { return (flags_[d] >> m) & 1u; }
  void mark(Dart d, int m) { flags_[d] = std::uint8_t(flags_[d] | (1u << m)); }
  void unmark(Dart d, int m) { flags_[d] = std::uint8_t(flags_[d] & ~(1u << m)); }
  void unmark_all(int m);

  // ---- orbits ----
  // Calls f(dart) once for each dart of the i-cell of d (i = 0 vertex, 1 edge, 2 face,
  // 3 volume); returns the number of darts. Uses the mark `m`, which the call leaves cleared,
  // and scratch lists of the map: f must not start another traversal.
  template <class F>
  std::size_t for_each_dart_of_cell(int i, Dart d, int m, F&& f);
  // Number of i-cells of the map (i = 0..3), counted with one mark.
  std::size_t count_cells(int i);

  // Checks the map's invariants; returns "" when valid, else the first violation in words:
  // beta1 and beta0 inverse permutations, beta2 and beta3 fixed-point-free involutions,
  // beta3 beta1 an involution (beta3(beta1(d)) == beta0(beta3(d))), every dart's vertex,
  // region and face attributes consistent with its cells (vertex(beta2(d)) ==
  // vertex(beta3(d)) == vertex(beta1(d)), region constant on volumes and different across
  // beta3, face constant on faces), all links to live darts.
  // Region and face ids are compared through `region` and `face` when given (maps whose
  // regions/faces were merged keep the original ids in the darts and resolve them so).
  std::string is_valid(const std::function<std::int32_t(std::int32_t)>& region = {},
    const std::function<std::int32_t(std::int32_t)>& face = {}) const;

private:
  // Calls push(d') for the darts one step from e inside its i-cell (vertex: beta1 beta2,
  // beta1 beta3, beta2 beta3 and inverses; edge: beta2, beta3; face: beta0, beta1, beta3;
  // volume: beta0, beta1, beta2); push ignores kNullDart.
  template <class Push>
  void neighbours_in_cell(int i, Dart e, Push&& push) const;

  struct DartData
  {
    Dart beta[4] = { kNullDart, kNullDart, kNullDart, kNullDart };
    std::uint32_t vertex = 0;
    std::int32_t region = 0;
    std::int32_t face = -1;
  };
  static constexpr std::uint8_t kFreeBit = 0x80;

  std::vector<DartData> darts_;
  std::vector<std::uint8_t> flags_;
  std::vector<Dart> freeList_;
  std::uint8_t usedMarks_ = 0;
  std::vector<Dart> stack_;   // orbit traversal scratch (so for_each_dart_of_cell is not
  std::vector<Dart> visited_; // reentrant: f must not start another traversal)
};

template <class Push>
void CombinatorialMap3::neighbours_in_cell(int i, Dart e, Push&& push) const
{
  const DartData& x = darts_[e];
  switch (i)
  {
    case 0:
      if (x.beta[2] != kNullDart)
      {
        push(darts_[x.beta[2]].beta[1]);
        push(darts_[x.beta[2]].beta[3]);
      }
      if (x.beta[3] != kNullDart)
      {
        push(darts_[x.beta[3]].beta[1]);
        push(darts_[x.beta[3]].beta[2]);
      }
      if (x.beta[0] != kNullDart)
      {
        push(darts_[x.beta[0]].beta[2]);
        push(darts_[x.beta[0]].beta[3]);
      }
      break;
    case 1:
      push(x.beta[2]);
      push(x.beta[3]);
      break;
    case 2:
      push(x.beta[0]);
      push(x.beta[1]);
      push(x.beta[3]);
      break;
    default:
      push(x.beta[0]);
      push(x.beta[1]);
      push(x.beta[2]);
      break;
  }
}

template <class F>
std::size_t CombinatorialMap3::for_each_dart_of_cell(int i, Dart d, int m, F&& f)
{
  std::size_t n = 0;
  std::vector<Dart>& visited = visited_;
  visited.clear();
  stack_.clear();
  stack_.push_back(d);
  mark(d, m);
  auto push = [&](Dart e) {
    if (e != kNullDart && !is_marked(e, m))
    {
      mark(e, m);
      stack_.push_back(e);
    }
  };
  while (!stack_.empty())
  {
    const Dart e = stack_.back();
    stack_.pop_back();
    visited.push_back(e);
    ++n;
    f(e);
    neighbours_in_cell(i, e, push);
  }
  for (Dart e : visited)
    unmark(e, m);
  return n;
}

} // namespace voxx

#endif
