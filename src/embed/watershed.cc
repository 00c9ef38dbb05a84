// The flooding follows skimage 0.19's watershed_raveled (segmentation/_watershed_cy.pyx with
// heap_general.pxi) and its markers skimage.morphology.local_minima + scipy.ndimage.label, step
// for step where the order matters:
//  - markers: plateaus of 1 - v (skimage inverts the image and looks for maxima, the image
//    padded with the inverted minimum: a plateau at that value touching the edge is no maximum);
//  - the image is padded by one pixel that is never flooded, and ravelled row-major, so that
//    the neighbours of a pixel are visited up, left, right, down;
//  - every marker pixel is pushed with age 0, in ravelled order; a pixel is labelled when it is
//    pushed (compactness 0, no watershed line), with age one more than the previous push;
//  - the heap orders by (value, age) and is the same binary heap, so that equal keys (marker
//    pixels of equal value) come off it in the same order as in skimage.
#include "df3d/embed/watershed.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "df3d/util/error.h"

namespace df3d {
namespace {

void CheckNoNaN(const Eigen::ArrayXXd& image, const char* what) {
  for (Eigen::Index c = 0; c < image.cols(); ++c) {
    for (Eigen::Index r = 0; r < image.rows(); ++r) {
      if (std::isnan(image(r, c))) ThrowInputError("{}: pixel (row {}, column {}) is NaN", what, r, c);
    }
  }
}

// 16 bytes, to keep the heap small: Watershed checks that the padded image's pixels fit 32 bits
// (skimage's ages are 32-bit too).
struct FloodItem {
  double value;
  std::uint32_t age;    // order of entry; 0 for all markers
  std::uint32_t index;  // ravelled, in the padded image
};

// A min-heap on (value, age) with the exact sift-up and sift-down of skimage's heap_general.pxi
// (not std::push_heap, whose pop moves the hole differently): the order in which equal keys leave
// it is part of the result.
class FloodHeap {
 public:
  bool empty() const { return items_.empty(); }

  void Push(const FloodItem& item) {
    items_.push_back(item);
    std::size_t child = items_.size() - 1;
    while (child > 0) {
      const std::size_t parent = (child - 1) / 2;
      if (!Before(items_[child], items_[parent])) break;
      std::swap(items_[child], items_[parent]);
      child = parent;
    }
  }

  FloodItem Pop() {
    const FloodItem top = items_.front();
    items_.front() = items_.back();
    items_.pop_back();
    const std::size_t n = items_.size();
    std::size_t i = 0;
    while (true) {
      const std::size_t left = 2 * i + 1, right = left + 1;
      if (left >= n) break;
      std::size_t smallest = Before(items_[left], items_[i]) ? left : i;
      if (right < n && Before(items_[right], items_[smallest])) smallest = right;
      if (smallest == i) break;
      std::swap(items_[i], items_[smallest]);
      i = smallest;
    }
    return top;
  }

 private:
  static bool Before(const FloodItem& a, const FloodItem& b) {
    if (a.value != b.value) return a.value < b.value;
    return a.age < b.age;
  }
  std::vector<FloodItem> items_;
};

}  // namespace

Eigen::ArrayXXi RegionalMinima(const Eigen::ArrayXXd& image) {
  CheckNoNaN(image, "regional minima");
  const Eigen::Index rows = image.rows(), cols = image.cols();
  Eigen::ArrayXXi labels = Eigen::ArrayXXi::Zero(rows, cols);
  if (rows == 0 || cols == 0) return labels;

  // skimage's inverted image, row-major; minima of the image are its maxima.
  std::vector<double> inverted(rows * cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) inverted[r * cols + c] = 1.0 - image(r, c);
  }
  // The padding's value: a plateau at it that touches the image's edge is not a maximum.
  const double padding = *std::min_element(inverted.begin(), inverted.end());

  // Flood each plateau once, from its first pixel in row-major order, which is also the order
  // in which scipy.ndimage.label numbers the maxima.
  std::vector<std::uint8_t> seen(inverted.size(), 0);
  std::vector<Eigen::Index> plateau;
  int next_label = 0;
  for (Eigen::Index start = 0; start < rows * cols; ++start) {
    if (seen[start]) continue;
    const double height = inverted[start];
    bool is_maximum = true;
    plateau.assign(1, start);
    seen[start] = 1;
    for (std::size_t k = 0; k < plateau.size(); ++k) {
      const Eigen::Index r = plateau[k] / cols, c = plateau[k] % cols;
      const Eigen::Index neighbour_rows[4] = {r - 1, r, r, r + 1};
      const Eigen::Index neighbour_cols[4] = {c, c - 1, c + 1, c};
      for (int i = 0; i < 4; ++i) {
        const Eigen::Index nr = neighbour_rows[i], nc = neighbour_cols[i];
        if (nr < 0 || nr >= rows || nc < 0 || nc >= cols) {
          if (height == padding) is_maximum = false;
          continue;
        }
        const Eigen::Index neighbour = nr * cols + nc;
        if (inverted[neighbour] == height) {
          if (!seen[neighbour]) {
            seen[neighbour] = 1;
            plateau.push_back(neighbour);
          }
        } else if (inverted[neighbour] > height) {
          is_maximum = false;
        }
      }
    }
    if (!is_maximum) continue;
    ++next_label;
    for (const Eigen::Index p : plateau) labels(p / cols, p % cols) = next_label;
  }
  return labels;
}

Eigen::ArrayXXi Watershed(const Eigen::ArrayXXd& image) {
  const Eigen::ArrayXXi markers = RegionalMinima(image);  // checks for NaN too
  const Eigen::Index rows = image.rows(), cols = image.cols();
  if (rows == 0 || cols == 0) return markers;

  // The padded image, row-major: label -1 marks the padding, which is never flooded.
  const Eigen::Index width = cols + 2;
  if ((rows + 2) * width >= std::numeric_limits<std::uint32_t>::max()) {
    ThrowInputError("watershed: the image of {} x {} pixels is too large", rows, cols);
  }
  std::vector<double> value((rows + 2) * width, 0.0);
  std::vector<std::int32_t> label((rows + 2) * width, -1);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      value[(r + 1) * width + c + 1] = image(r, c);
      label[(r + 1) * width + c + 1] = markers(r, c);
    }
  }

  FloodHeap heap;
  for (Eigen::Index p = 0; p < static_cast<Eigen::Index>(label.size()); ++p) {
    if (label[p] > 0) heap.Push({value[p], 0, static_cast<std::uint32_t>(p)});
  }
  const Eigen::Index offsets[4] = {-width, -1, 1, width};
  std::uint32_t age = 1;
  while (!heap.empty()) {
    const FloodItem item = heap.Pop();
    for (const Eigen::Index offset : offsets) {
      const Eigen::Index neighbour = item.index + offset;
      if (label[neighbour] != 0) continue;  // labelled already, or padding
      label[neighbour] = label[item.index];
      heap.Push({value[neighbour], ++age, static_cast<std::uint32_t>(neighbour)});
    }
  }

  Eigen::ArrayXXi labels(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) labels(r, c) = label[(r + 1) * width + c + 1];
  }
  return labels;
}

}  // namespace df3d
