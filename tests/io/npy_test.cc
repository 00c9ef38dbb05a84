#include "df3d/io/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numeric>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

TEST(Npy, RoundTripOfACandidatesShapedArray) {
  testing::TempDir dir;
  // (cameras, frames, joints, K, 3) as correct reads it.
  const std::vector<std::size_t> shape = {7, 2, 38, 10, 3};
  std::vector<float> values(7 * 2 * 38 * 10 * 3);
  std::iota(values.begin(), values.end(), 0.5f);
  values[17] = std::nanf("");
  WriteNpy(dir / "candidates.npy", shape, values.data());

  const std::string bytes = ReadTextFile(dir / "candidates.npy");
  EXPECT_EQ(bytes.substr(0, 6), "\x93NUMPY");
  const std::size_t header_length =
      static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  EXPECT_EQ((10 + header_length) % 64, 0u) << "data is 64-byte aligned";
  EXPECT_NE(bytes.find("'shape': (7, 2, 38, 10, 3)"), std::string::npos);

  const NpyArray array = ReadNpy(dir / "candidates.npy");
  EXPECT_EQ(array.descr, "<f4");
  EXPECT_EQ(array.shape, shape);
  ASSERT_EQ(array.size(), values.size());
  EXPECT_EQ(array.data<float>()[1000], values[1000]);
  EXPECT_TRUE(std::isnan(array.data<float>()[17]));
  EXPECT_THROW(array.data<double>(), InputError);
}

TEST(Npy, OneDimensionalAndScalarShapes) {
  testing::TempDir dir;
  const std::int64_t values[3] = {1, -2, 3};
  WriteNpy<std::int64_t>(dir / "a.npy", {3}, values);
  const NpyArray a = ReadNpy(dir / "a.npy");
  EXPECT_EQ(a.shape, std::vector<std::size_t>{3});
  EXPECT_EQ(a.data<std::int64_t>()[1], -2);
  const double scalar = 2.5;
  WriteNpy<double>(dir / "s.npy", {}, &scalar);
  const NpyArray s = ReadNpy(dir / "s.npy");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.data<double>()[0], 2.5);
}

TEST(Npy, MalformedFilesAreRejected) {
  testing::TempDir dir;
  const float values[4] = {1, 2, 3, 4};
  WriteNpy<float>(dir / "ok.npy", {2, 2}, values);
  const std::string good = ReadTextFile(dir / "ok.npy");
  const auto expect = [&](const std::string& bytes, const std::string& message) {
    testing::WriteFile(dir / "bad.npy", bytes);
    try {
      ReadNpy(dir / "bad.npy");
      ADD_FAILURE() << "expected: " << message;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(message), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("bad.npy"), std::string::npos);
    }
  };
  expect("not numpy at all", "bad magic");
  expect(good.substr(0, good.size() - 4), "truncated");
  std::string fortran = good;
  fortran.replace(fortran.find("False"), 5, "True ");
  expect(fortran, "Fortran");
  std::string big_endian = good;
  big_endian.replace(big_endian.find("<f4"), 3, ">f4");
  expect(big_endian, "unsupported dtype");
}

// numpy itself reads what df3d writes (skipped without Debian's python3-numpy).
TEST(Npy, NumpyLoadsIt) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "python3-numpy not installed";
  }
  testing::TempDir dir;
  const float values[6] = {0.5f, 1.5f, 2.5f, 3.5f, 4.5f, 5.5f};
  WriteNpy<float>(dir / "a.npy", {2, 3}, values);
  const std::string command = "/usr/bin/python3 -c \"import numpy as np; a = np.load('" +
                              (dir / "a.npy").string() +
                              "'); assert a.shape == (2, 3) and a.dtype == np.float32 and a[1, 2] == 5.5\"";
  EXPECT_EQ(std::system(command.c_str()), 0);
}

}  // namespace
}  // namespace df3d
