#include <gtest/gtest.h>

#include "drone_io/xml_lite.h"
#include "tests/test_support.h"

namespace aeroscan::drone_io::xml {
namespace {

using aeroscan::testing::ErrorMessage;

TEST(XmlLite, ReadsElementsAttributesTextAndEntities) {
  const auto root = Parse(
      "<?xml version=\"1.0\"?>\n<!-- c -->\n<kml xmlns:wpml='u'>\n"
      "  <wpml:a x=\"1 &amp; 2\">t &lt;&#65;&#x42;&gt;<![CDATA[<raw>]]></wpml:a>\n  <b/>\n</kml>\n",
      "t.kml");
  EXPECT_EQ(root->name, "kml");
  ASSERT_NE(root->Child("a"), nullptr);
  EXPECT_EQ(root->Child("a")->name, "wpml:a");
  EXPECT_EQ(root->Child("a")->attributes[0].second, "1 & 2");
  EXPECT_EQ(root->Child("a")->Trimmed(), "t <AB><raw>");
  EXPECT_EQ(root->Child("a")->line, 4);
  EXPECT_NE(root->Child("b"), nullptr);
}

TEST(XmlLite, RefusesMalformedDocumentsNamingTheLine) {
  EXPECT_NE(ErrorMessage([] {
              Parse("<a>\n<b>\n</a>", "f.kml");
            }).find("f.kml: line 3: not well-formed XML: </a> closes <b>"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { Parse("", "f.kml"); }).find("no root element"), std::string::npos);
  EXPECT_NE(ErrorMessage([] { Parse("<a>&ent;</a>", "f.kml"); }).find("unknown entity"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              Parse("<!DOCTYPE a [<!ENTITY x 'y'>]><a/>", "f");
            }).find("internal subset"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { Parse(std::string(300, '<'), "f"); }).find("not well-formed"),
            std::string::npos);
  std::string deep;
  for (int i = 0; i < 300; ++i) deep += "<a>";
  EXPECT_NE(ErrorMessage([&] { Parse(deep, "f"); }).find("deeper than 256"), std::string::npos);
}

}  // namespace
}  // namespace aeroscan::drone_io::xml
