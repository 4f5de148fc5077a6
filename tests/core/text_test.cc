// Message text: quote() and one_line() keep any bytes a file holds printable and short.
#include "hair/text.h"

#include <gtest/gtest.h>

namespace hair {
namespace {

TEST(Text, QuoteEscapesEverythingButPrintableAscii) {
  EXPECT_EQ(quote("swing_slide"), "'swing_slide'");
  EXPECT_EQ(quote(std::string("a\0b\n\xff", 5)), "'a\\x00b\\x0a\\xff'");
  EXPECT_EQ(quote("it's a\\b"), "'it\\'s a\\\\b'");
  EXPECT_EQ(quote("caf\xc3\xa9"), "'caf\\xc3\\xa9'");
  EXPECT_EQ(quote(""), "''");
}

TEST(Text, QuoteCutsAtMaxCharactersOfTheText) {
  EXPECT_EQ(quote(std::string(40, 'x')), "'" + std::string(40, 'x') + "'");
  EXPECT_EQ(quote(std::string(41, 'x')), "'" + std::string(40, 'x') + "...'");
  EXPECT_EQ(quote("abcdef", 3), "'abc...'");
  // Escapes count as one character of the text each.
  EXPECT_EQ(quote("\x01\x02\x03\x04", 2), "'\\x01\\x02...'");
}

TEST(Text, OneLineEscapesAndKeepsBothEnds) {
  EXPECT_EQ(one_line("line 1\nline 2"), "line 1\\x0aline 2");
  const std::string long_text = "head " + std::string(1000, '[') + " verdict";
  const std::string line = one_line(long_text, 100);
  EXPECT_EQ(line.size(), 100u);
  EXPECT_EQ(line.substr(0, 5), "head ");
  EXPECT_EQ(line.substr(line.size() - 8), " verdict");
  EXPECT_NE(line.find(" ... "), std::string::npos);
  EXPECT_EQ(one_line("short", 100), "short");
}

}  // namespace
}  // namespace hair
