// .npy reading and expert-library validation: every bad file is named.

#include <catch2/catch.hpp>

#include <fstream>

#include "armada/float_core/expert_library.hpp"
#include "armada/float_core/npy.hpp"
#include "process.hpp"

namespace {

namespace fc = armada::float_core;

void write_bytes(const std::string& path, const std::string& header, std::size_t data_bytes) {
    std::string padded = header;
    while ((10 + padded.size() + 1) % 64 != 0) {
        padded += ' ';
    }
    padded += '\n';
    std::ofstream out(path, std::ios::binary);
    out.write("\x93NUMPY\x01\x00", 8);
    const char size[2] = {static_cast<char>(padded.size() & 0xff), static_cast<char>(padded.size() >> 8)};
    out.write(size, 2);
    out << padded;
    out << std::string(data_bytes, '\0');
}

fc::EmbeddingMatrix demo(int rows, int cols, float offset) {
    fc::EmbeddingMatrix m(rows, cols);
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            m(r, c) = offset + static_cast<float>(r * cols + c + 1);
        }
    }
    return m;
}

}  // namespace

TEST_CASE("a written .npy reads back exactly") {
    const std::string dir = armada::test::scratch_dir("npy-roundtrip");
    const auto original = demo(7, 5, 0.5F);
    REQUIRE(fc::write_npy(dir + "/a.npy", original).ok());
    auto back = fc::read_npy(dir + "/a.npy");
    REQUIRE(back.ok());
    CHECK(back->cast<float>() == original);
}

TEST_CASE("Fortran-order arrays are read in the right layout") {
    const std::string path = armada::test::scratch_dir("npy-fortran") + "/f.npy";
    write_bytes(path, "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }", 0);
    {
        std::ofstream out(path, std::ios::binary | std::ios::app);
        const double column_major[6] = {1, 4, 2, 5, 3, 6};  // [[1,2,3],[4,5,6]]
        out.write(reinterpret_cast<const char*>(column_major), sizeof(column_major));
    }
    auto m = fc::read_npy(path);
    REQUIRE(m.ok());
    CHECK((*m)(0, 2) == 3.0);
    CHECK((*m)(1, 0) == 4.0);
}

TEST_CASE("bad .npy files are refused with the file and the reason") {
    const std::string dir = armada::test::scratch_dir("npy-bad");
    struct Bad {
        const char* name;
        std::string header;
        std::size_t bytes;
        std::string message;
    };
    const std::vector<Bad> cases{
        {"int.npy", "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3), }", 24,
         "dtype '<i4' is not supported: expected float32 ('<f4') or float64 ('<f8')"},
        {"three_d.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }", 96,
         "array has 3 dimensions (2, 3, 4); expected 2 (steps, embedding dimension)"},
        {"empty.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }", 0, "array is empty (shape 0 x 3)"},
        {"short.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 10,
         "truncated: shape 2 x 3 needs 24 bytes of data, the file has 10"},
        {"big_endian.npy", "{'descr': '>f4', 'fortran_order': False, 'shape': (2, 3), }", 24,
         "dtype '>f4' is not supported: expected float32 ('<f4') or float64 ('<f8')"},
        // Crafted shapes: bounded before anything is allocated.
        {"negative.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (-5, 3), }", 60,
         "shape (-5, 3) has a negative or oversized dimension"},
        {"overflow.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999, 3), }", 24,
         "shape (99999999999999999999, 3) has a negative or oversized dimension"},
        {"huge.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (2147483648, 2147483648), }", 24,
         "truncated: shape 2147483648 x 2147483648 needs 36893488147419103232 bytes of data, the file has 24"},
    };
    for (const auto& bad : cases) {
        const std::string path = dir + "/" + bad.name;
        write_bytes(path, bad.header, bad.bytes);
        auto read = fc::read_npy(path);
        REQUIRE_FALSE(read.ok());
        CHECK(read.error().message == path + ": " + bad.message);
    }
    std::ofstream(dir + "/text.npy") << "hello";
    CHECK(fc::read_npy(dir + "/text.npy").error().message == dir + "/text.npy: not a .npy file (bad magic)");
    CHECK(fc::read_npy("/dev/zero").error().message == "/dev/zero: not a regular file");
}

TEST_CASE("a NaN in a demonstration is refused with its position") {
    const std::string dir = armada::test::scratch_dir("npy-nan");
    auto m = demo(3, 2, 0.0F);
    m(2, 1) = std::numeric_limits<float>::quiet_NaN();
    REQUIRE(fc::write_npy(dir + "/nan.npy", m).ok());
    auto read = fc::read_npy(dir + "/nan.npy");
    REQUIRE_FALSE(read.ok());
    CHECK(read.error().message == dir + "/nan.npy: non-finite value nan at row 2, column 1");
}

TEST_CASE("an expert library pads to the longest demonstration and checks dimensions") {
    const std::string dir = armada::test::scratch_dir("library");
    REQUIRE(fc::write_npy(dir + "/a.npy", demo(4, 3, 0.0F)).ok());
    REQUIRE(fc::write_npy(dir + "/b.npy", demo(9, 3, 1.0F)).ok());
    auto library = fc::ExpertLibrary::load(dir);
    REQUIRE(library.ok());
    CHECK(library->size() == 2);
    CHECK(library->max_length() == 9);
    CHECK(library->dimension() == 3);
    CHECK(library->expert(0).length == 4);
    CHECK(library->expert(1).first_row == 4);
    CHECK(library->rows<float>().row(0).norm() == Approx(1.0));

    REQUIRE(fc::write_npy(dir + "/c.npy", demo(5, 4, 0.0F)).ok());
    auto mismatch = fc::ExpertLibrary::load(dir);
    REQUIRE_FALSE(mismatch.ok());
    CHECK(mismatch.error().message == dir + "/c.npy: embedding dimension 4 differs from 3 (" + dir + "/a.npy)");
}

TEST_CASE("an empty or missing library folder, or a zero vector, is named") {
    const std::string dir = armada::test::scratch_dir("library-empty");
    CHECK(fc::ExpertLibrary::load(dir).error().message == dir + ": no .npy demonstrations in the folder");
    CHECK(fc::ExpertLibrary::load(dir + "/nope").error().message ==
          dir + "/nope: expert library folder does not exist");
    fc::EmbeddingMatrix zero = fc::EmbeddingMatrix::Zero(2, 3);
    zero(0, 0) = 1.0F;
    REQUIRE(fc::write_npy(dir + "/zero.npy", zero).ok());
    CHECK(fc::ExpertLibrary::load(dir).error().message == dir + "/zero.npy: row 1 is a zero vector (cosine undefined)");
}
