#include <gtest/gtest.h>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/core/image_view.h"

namespace agrivo {

TEST(Error, IoErrorNamesFileAndLine) {
  const IoError e("cam0/data.csv", 12, "bad time stamp");
  EXPECT_STREQ(e.what(), "cam0/data.csv:12: bad time stamp");
  EXPECT_EQ(e.file(), "cam0/data.csv");
  EXPECT_EQ(e.line(), 12);
  EXPECT_EQ(e.message(), "bad time stamp");
  EXPECT_STREQ(IoError("a.yaml", 0, "missing").what(), "a.yaml: missing");
}

TEST(Error, CheckThrowsWithMessage) {
  EXPECT_NO_THROW(AGRIVO_CHECK(1 + 1 == 2, "fine"));
  try {
    const int n = 3;
    AGRIVO_CHECK(n < 2, "n = " << n);
    FAIL() << "no throw";
  } catch (const CheckError& e) {
    EXPECT_NE(std::string(e.what()).find("n < 2: n = 3"), std::string::npos) << e.what();
  }
}

TEST(ImageView, StrideAndAccess) {
  std::uint8_t buf[3 * 8] = {};
  buf[2 * 8 + 1] = 42;
  const ImageViewU8 view(buf, 5, 3, 8);
  EXPECT_TRUE(view.valid());
  EXPECT_EQ(view(1, 2), 42);
  EXPECT_TRUE(view.contains(4, 2));
  EXPECT_FALSE(view.contains(5, 0));
  EXPECT_FALSE(ImageViewU8(buf, 9, 3, 8).valid());
  EXPECT_EQ(ImageViewU8(buf, 5, 3).stride_bytes, 5);
}

}  // namespace agrivo
