#include <gtest/gtest.h>

#include "drone_io/xml_tree.h"
#include "tests/test_support.h"

namespace aeroscan::drone_io::xml {
namespace {

using aeroscan::testing::ErrorMessage;

TEST(XmlTree, ReadsElementsAttributesTextAndEntities) {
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

TEST(XmlTree, RefusesMalformedDocumentsNamingTheLine) {
  auto error = [](const std::string& text) { return ErrorMessage([&] { Parse(text, "f.kml"); }); };
  EXPECT_NE(error("<a>\n<b>\n</a>").find("f.kml: line 2: not well-formed XML: <b> is not closed"),
            std::string::npos);
  EXPECT_NE(error("<a>\n<b>").find("f.kml: line 2: not well-formed XML: <b> is not closed"),
            std::string::npos);
  EXPECT_NE(error("").find("f.kml: line 1: not well-formed XML: no root element"),
            std::string::npos);
  EXPECT_NE(
      error("<a>\n\n&ent;</a>").find("f.kml: line 3: not well-formed XML: unknown entity &ent;"),
      std::string::npos);
  EXPECT_NE(error("<a>\n<b x='&lol;'/></a>").find("line 2: not well-formed XML: unknown entity"),
            std::string::npos);
  EXPECT_NE(error("<a>x\n&amp</a>").find("line 2: not well-formed XML: bad entity reference"),
            std::string::npos);
  EXPECT_NE(error("<a>&#xZZ;</a>").find("bad character reference"), std::string::npos);
  EXPECT_NE(error("<a/>\n<b/>").find("line 2: not well-formed XML: a second root element <b>"),
            std::string::npos);
  EXPECT_NE(error("text<a/>").find("text outside the root element"), std::string::npos);
  EXPECT_NE(error("<a>\n<b x=1/></a>").find("line 2: not well-formed XML: a malformed or unquoted"),
            std::string::npos);
  EXPECT_NE(error("<a>\n\n<![CDATA[x").find("line 3: not well-formed XML: unterminated CDATA"),
            std::string::npos);
  EXPECT_NE(error(std::string(300, '<')).find("f.kml: line 1: not well-formed XML"),
            std::string::npos);
  std::string deep;
  for (int i = 0; i < 300; ++i) deep += "<a>";
  EXPECT_NE(error(deep).find("nested deeper than 100"), std::string::npos);
}

// The billion laughs: entities declared in a DOCTYPE's internal subset,
// each expanding to ten of the one before. Refused before any expansion.
TEST(XmlTree, RefusesEntityDeclarationsLikeTheBillionLaughs) {
  std::string laughs = "<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [\n <!ENTITY lol \"lol\">\n";
  for (int i = 1; i <= 9; ++i) {
    laughs += " <!ENTITY lol" + std::to_string(i) + " \"";
    for (int k = 0; k < 10; ++k) laughs += "&lol" + (i > 1 ? std::to_string(i - 1) : "") + ";";
    laughs += "\">\n";
  }
  laughs += "]>\n<lolz>&lol9;</lolz>\n";
  const std::string message = ErrorMessage([&] { Parse(laughs, "f.kml"); });
  EXPECT_NE(message.find("f.kml: line 2: not well-formed XML: DOCTYPE with an internal subset"),
            std::string::npos)
      << message;
  // Without the subset, the reference alone is an unknown entity.
  EXPECT_NE(ErrorMessage([] { Parse("<lolz>&lol9;</lolz>", "f.kml"); }).find("unknown entity"),
            std::string::npos);
  // A plain DOCTYPE, comments and processing instructions are skipped.
  const auto root =
      Parse("<?xml version='1.0'?><!DOCTYPE kml><!-- c --><kml><!-- d -->t</kml>", "f");
  EXPECT_EQ(root->name, "kml");
  EXPECT_EQ(root->Trimmed(), "t");
}

}  // namespace
}  // namespace aeroscan::drone_io::xml
