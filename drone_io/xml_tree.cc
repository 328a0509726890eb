#include "drone_io/xml_tree.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cstdint>

#include "base/error.h"

namespace aeroscan::drone_io::xml {
namespace {

void AppendUtf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

[[noreturn]] void Fail(const std::string& source, int line, const std::string& what) {
  throw BadInputError(source + ": line " + std::to_string(std::max(1, line)) +
                      ": not well-formed XML: " + what);
}

// Decodes the entity and character references of raw text or an attribute
// value (tinyxml2 leaves them to us, so that only the five XML entities
// pass); `line` is the line of raw[line_from] (tinyxml2 numbers a text by
// its first character that is not white space).
std::string Decode(const std::string& raw, int line, size_t line_from, const std::string& source) {
  std::string out;
  out.reserve(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] != '&') {
      out += raw[i];
      continue;
    }
    const int at =
        line + static_cast<int>(std::count(raw.begin() + static_cast<long>(std::min(line_from, i)),
                                           raw.begin() + static_cast<long>(i), '\n'));
    const size_t semi = raw.find(';', i);
    if (semi == std::string::npos || semi - i > 12) Fail(source, at, "bad entity reference");
    const std::string ref = raw.substr(i + 1, semi - i - 1);
    if (ref == "lt") {
      out += '<';
    } else if (ref == "gt") {
      out += '>';
    } else if (ref == "amp") {
      out += '&';
    } else if (ref == "quot") {
      out += '"';
    } else if (ref == "apos") {
      out += '\'';
    } else if (ref.size() > 1 && ref[0] == '#') {
      uint32_t cp = 0;
      const bool hex = ref[1] == 'x';
      const size_t first = hex ? 2 : 1;
      if (first >= ref.size()) Fail(source, at, "bad character reference &" + ref + ";");
      for (size_t k = first; k < ref.size(); ++k) {
        const char c = ref[k];
        int digit = -1;
        if (c >= '0' && c <= '9')
          digit = c - '0';
        else if (hex && c >= 'a' && c <= 'f')
          digit = c - 'a' + 10;
        else if (hex && c >= 'A' && c <= 'F')
          digit = c - 'A' + 10;
        if (digit < 0) Fail(source, at, "bad character reference &" + ref + ";");
        cp = cp * (hex ? 16 : 10) + digit;
        if (cp > 0x10FFFF) Fail(source, at, "character reference out of range");
      }
      AppendUtf8(out, cp);
    } else {
      Fail(source, at, "unknown entity &" + ref + "; (only the five XML entities are accepted)");
    }
    i = semi;
  }
  return out;
}

// tinyxml2's error in words; its message names the element involved.
std::string DescribeError(const tinyxml2::XMLDocument& doc) {
  const std::string str = doc.ErrorStr();
  const size_t named = str.find("XMLElement name=");
  const std::string element = named == std::string::npos ? "" : "<" + str.substr(named + 16) + ">";
  switch (doc.ErrorID()) {
    case tinyxml2::XML_ERROR_EMPTY_DOCUMENT:
      return "no root element (empty or not XML)";
    case tinyxml2::XML_ERROR_MISMATCHED_ELEMENT:
      return element + " is not closed by its own end tag";
    case tinyxml2::XML_ERROR_PARSING_ELEMENT:
      return "a malformed tag" + (element.empty() ? "" : " in " + element);
    case tinyxml2::XML_ERROR_PARSING_ATTRIBUTE:
      return "a malformed or unquoted attribute" + (element.empty() ? "" : " in " + element);
    case tinyxml2::XML_ERROR_PARSING_TEXT:
      return "malformed text";
    case tinyxml2::XML_ERROR_PARSING_CDATA:
      return "unterminated CDATA section";
    case tinyxml2::XML_ERROR_PARSING_COMMENT:
      return "unterminated comment";
    case tinyxml2::XML_ERROR_PARSING_DECLARATION:
      return "malformed declaration";
    case tinyxml2::XML_ERROR_PARSING_UNKNOWN:
      return "malformed markup (<!...>)";
    case tinyxml2::XML_ELEMENT_DEPTH_EXCEEDED:
      return "elements nested deeper than " + std::to_string(TINYXML2_MAX_ELEMENT_DEPTH);
    default:
      return doc.ErrorName();
  }
}

std::unique_ptr<Element> Convert(const tinyxml2::XMLElement& from, const std::string& source) {
  auto element = std::make_unique<Element>();
  element->name = from.Name();
  element->line = from.GetLineNum();
  for (const tinyxml2::XMLAttribute* a = from.FirstAttribute(); a != nullptr; a = a->Next())
    element->attributes.emplace_back(a->Name(), Decode(a->Value(), a->GetLineNum(), 0, source));
  for (const tinyxml2::XMLNode* n = from.FirstChild(); n != nullptr; n = n->NextSibling()) {
    if (const tinyxml2::XMLElement* child = n->ToElement()) {
      element->children.push_back(Convert(*child, source));
    } else if (const tinyxml2::XMLText* text = n->ToText()) {
      const std::string raw = text->Value();
      element->text +=
          text->CData() ? raw
                        : Decode(raw, text->GetLineNum(), raw.find_first_not_of(" \t\r\n"), source);
    } else if (const tinyxml2::XMLUnknown* unknown = n->ToUnknown()) {
      Fail(source, unknown->GetLineNum(),
           "<!" + std::string(unknown->Value()).substr(0, 16) + "> inside <" + element->name + ">");
    }
  }
  return element;
}

}  // namespace

std::string Element::LocalName() const {
  const size_t colon = name.find(':');
  return colon == std::string::npos ? name : name.substr(colon + 1);
}

const Element* Element::Child(const std::string& local) const {
  for (const auto& c : children) {
    if (c->LocalName() == local) return c.get();
  }
  return nullptr;
}

std::vector<const Element*> Element::Children(const std::string& local) const {
  std::vector<const Element*> out;
  for (const auto& c : children) {
    if (c->LocalName() == local) out.push_back(c.get());
  }
  return out;
}

void Element::Find(const std::string& local, std::vector<const Element*>& out) const {
  for (const auto& c : children) {
    if (c->LocalName() == local) out.push_back(c.get());
    c->Find(local, out);
  }
}

std::string Element::Trimmed() const {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const size_t last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::unique_ptr<Element> Parse(const std::string& text, const std::string& source) {
  // Entities stay raw (Decode refuses all but five); white space is kept as
  // written, as the text of an element is.
  tinyxml2::XMLDocument doc(/*processEntities=*/false, tinyxml2::PRESERVE_WHITESPACE);
  doc.Parse(text.data(), text.size());
  if (doc.Error()) Fail(source, doc.ErrorLineNum(), DescribeError(doc));
  const tinyxml2::XMLElement* root = nullptr;
  for (const tinyxml2::XMLNode* n = doc.FirstChild(); n != nullptr; n = n->NextSibling()) {
    if (const tinyxml2::XMLElement* e = n->ToElement()) {
      if (root != nullptr)
        Fail(source, e->GetLineNum(), "a second root element <" + std::string(e->Name()) + ">");
      root = e;
    } else if (const tinyxml2::XMLText* t = n->ToText()) {
      if (std::string(t->Value()).find_first_not_of(" \t\r\n") != std::string::npos)
        Fail(source, t->GetLineNum(), "text outside the root element");
    } else if (const tinyxml2::XMLUnknown* u = n->ToUnknown()) {
      // A DOCTYPE may declare entities in its internal subset (the billion
      // laughs): refused, since only the five XML entities are accepted.
      const std::string value = u->Value();
      if (value.rfind("DOCTYPE", 0) == 0 && value.find('[') != std::string::npos)
        Fail(source, u->GetLineNum(), "DOCTYPE with an internal subset is not accepted");
    }
  }
  if (root == nullptr) Fail(source, 1, "no root element (empty or not XML)");
  return Convert(*root, source);
}

std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace aeroscan::drone_io::xml
