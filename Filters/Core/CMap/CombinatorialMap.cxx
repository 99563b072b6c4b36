#include "CMap/CombinatorialMap.h"

#include <sstream>

namespace voxx
{

Dart CombinatorialMap3::create_dart()
{
  if (!freeList_.empty())
  {
    const Dart d = freeList_.back();
    freeList_.pop_back();
    darts_[d] = DartData{};
    flags_[d] = 0;
    return d;
  }
  darts_.emplace_back();
  flags_.push_back(0);
  return Dart(darts_.size() - 1);
}

void CombinatorialMap3::erase_dart(Dart d)
{
  darts_[d] = DartData{};
  flags_[d] = kFreeBit;
  freeList_.push_back(d);
}

void CombinatorialMap3::reserve(std::size_t n)
{
  darts_.reserve(n);
  flags_.reserve(n);
}

void CombinatorialMap3::clear()
{
  darts_.clear();
  flags_.clear();
  freeList_.clear();
  usedMarks_ = 0;
}

void CombinatorialMap3::link_beta1(Dart a, Dart b)
{
  darts_[a].beta[1] = b;
  darts_[b].beta[0] = a;
}

void CombinatorialMap3::link_beta(int i, Dart a, Dart b)
{
  if (i <= 1)
  {
    if (i == 1)
      link_beta1(a, b);
    else
      link_beta1(b, a);
    return;
  }
  darts_[a].beta[i] = b;
  darts_[b].beta[i] = a;
}

void CombinatorialMap3::unlink_beta(int i, Dart a)
{
  const Dart b = darts_[a].beta[i];
  if (b == kNullDart)
    return;
  darts_[a].beta[i] = kNullDart;
  if (i == 0)
    darts_[b].beta[1] = kNullDart;
  else if (i == 1)
    darts_[b].beta[0] = kNullDart;
  else
    darts_[b].beta[i] = kNullDart;
}

bool CombinatorialMap3::sew2(Dart a, Dart b)
{
  if (a == b || !is_free(2, a) || !is_free(2, b))
    return false;
  link_beta(2, a, b);
  return true;
}

bool CombinatorialMap3::sew3(Dart a, Dart b)
{
  // Check first (same length, all 3-free), then link.
  Dart x = a, y = b;
  do
  {
    if (!is_free(3, x) || !is_free(3, y) || x == y || is_free(1, x) || is_free(0, y))
      return false;
    x = beta1(x);
    y = beta0(y);
  } while (x != a && y != b);
  if (x != a || y != b)
    return false;
  x = a;
  y = b;
  do
  {
    link_beta(3, x, y);
    x = beta1(x);
    y = beta0(y);
  } while (x != a);
  return true;
}

int CombinatorialMap3::reserve_mark()
{
  for (int m = 0; m < kNumberOfMarks; ++m)
    if (!(usedMarks_ & (1u << m)))
    {
      usedMarks_ = std::uint8_t(usedMarks_ | (1u << m));
      return m;
    }
  return -1;
}

void CombinatorialMap3::free_mark(int m)
{
  // The mark must already be clear on every dart (orbit traversals clear theirs; erased darts
  // lose their marks): clearing here would cost a pass over all darts at every release.
  usedMarks_ = std::uint8_t(usedMarks_ & ~(1u << m));
}

void CombinatorialMap3::unmark_all(int m)
{
  const std::uint8_t keep = std::uint8_t(~(1u << m));
  for (auto& f : flags_)
    f &= keep;
}

std::size_t CombinatorialMap3::count_cells(int i)
{
  const int m = reserve_mark();
  if (m < 0)
    return 0;
  std::size_t cells = 0;
  std::vector<Dart> st;
  auto push = [&](Dart e) {
    if (e != kNullDart && !is_marked(e, m))
    {
      mark(e, m);
      st.push_back(e);
    }
  };
  for (Dart d = 0; d < darts_.size(); ++d)
  {
    if (!is_alive(d) || is_marked(d, m))
      continue;
    ++cells;
    push(d);
    while (!st.empty())
    {
      const Dart e = st.back();
      st.pop_back();
      neighbours_in_cell(i, e, push);
    }
  }
  unmark_all(m);
  free_mark(m);
  return cells;
}

std::string CombinatorialMap3::is_valid(const std::function<std::int32_t(std::int32_t)>& regionOf,
  const std::function<std::int32_t(std::int32_t)>& faceOf) const
{
  auto R = [&](Dart e) { return regionOf ? regionOf(darts_[e].region) : darts_[e].region; };
  auto F = [&](Dart e) { return faceOf ? faceOf(darts_[e].face) : darts_[e].face; };
  std::ostringstream err;
  auto alive = [&](Dart e) { return e != kNullDart && is_alive(e); };
  for (Dart d = 0; d < darts_.size(); ++d)
  {
    if (!is_alive(d))
      continue;
    const DartData& x = darts_[d];
    for (int i = 0; i < 4; ++i)
      if (!alive(x.beta[i]))
      {
        err << "dart " << d << ": beta" << i << " is " << (x.beta[i] == kNullDart ? "free" : "a dead dart")
            << " (the map must be closed)";
        return err.str();
      }
    if (darts_[x.beta[1]].beta[0] != d)
      return "dart " + std::to_string(d) + ": beta0(beta1(d)) != d";
    if (darts_[x.beta[0]].beta[1] != d)
      return "dart " + std::to_string(d) + ": beta1(beta0(d)) != d";
    for (int i = 2; i < 4; ++i)
    {
      if (x.beta[i] == d)
        return "dart " + std::to_string(d) + ": beta" + std::to_string(i) + " has a fixed point";
      if (darts_[x.beta[i]].beta[i] != d)
        return "dart " + std::to_string(d) + ": beta" + std::to_string(i) + " is not an involution";
    }
    if (darts_[x.beta[1]].beta[3] != darts_[x.beta[3]].beta[0])
      return "dart " + std::to_string(d) + ": beta3 beta1 is not an involution";
    const std::uint32_t end = darts_[x.beta[1]].vertex;
    if (darts_[x.beta[2]].vertex != end || darts_[x.beta[3]].vertex != end)
      return "dart " + std::to_string(d) + ": its beta2/beta3 partners do not start where it ends";
    if (R(x.beta[1]) != R(d) || R(x.beta[2]) != R(d))
      return "dart " + std::to_string(d) + ": region not constant on its volume";
    if (R(x.beta[3]) == R(d))
      return "dart " + std::to_string(d) + ": beta3 joins two volumes of one region";
    if (F(x.beta[1]) != F(d) || F(x.beta[3]) != F(d))
      return "dart " + std::to_string(d) + ": face not constant on its face";
  }
  return "";
}

} // namespace voxx
