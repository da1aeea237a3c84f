// Byte counts of the resource guards' messages and limits (mbkin/core/resources.hpp).
#include <catch2/catch.hpp>

#include <string>

#include <mbkin/core/resources.hpp>

using namespace mbkin;

TEST_CASE("formatBytes states an estimate in the largest binary unit", "[core][resources]") {
  CHECK(formatBytes(100.0) == "100 bytes");
  CHECK(formatBytes(2048.0) == "2 KiB");
  CHECK(formatBytes(512.0 * kMiB) == "512 MiB");
  CHECK(formatBytes(16.84 * kGiB) == "16.8 GiB");
}

TEST_CASE("parseByteCount reads numbers with binary suffixes and refuses anything else", "[core][resources]") {
  double b = -1.0;
  CHECK((parseByteCount("1000000", b) && b == 1e6));
  CHECK((parseByteCount("0", b) && b == 0.0));
  CHECK((parseByteCount("4G", b) && b == 4.0 * kGiB));
  CHECK((parseByteCount("512M", b) && b == 512.0 * kMiB));
  CHECK((parseByteCount("1.5GiB", b) && b == 1.5 * kGiB));
  CHECK((parseByteCount("64k", b) && b == 64.0 * kKiB));
  CHECK((parseByteCount("2T", b) && b == 2048.0 * kGiB));
  CHECK((parseByteCount("100B", b) && b == 100.0));
  b = 7.0;
  for (const char* bad : {"", "G", "-1G", "1e9", "1..5G", "4X", "4GG", "4 G", "inf", "nan"}) {
    INFO(bad);
    CHECK_FALSE(parseByteCount(bad, b));
    CHECK(b == 7.0);
  }
}
