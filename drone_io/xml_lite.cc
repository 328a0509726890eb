#include "drone_io/xml_lite.h"

#include <cstdint>

#include "base/error.h"

namespace aeroscan::drone_io::xml {
namespace {

constexpr int kMaxDepth = 256;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool IsNameChar(char c) {
  return !(IsSpace(c) || c == '>' || c == '/' || c == '=' || c == '<' || c == '"' || c == '\'' ||
           c == '\0');
}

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

class Parser {
 public:
  Parser(const std::string& text, const std::string& source) : s_(text), source_(source) {}

  std::unique_ptr<Element> Document() {
    std::unique_ptr<Element> root;
    while (true) {
      SkipSpace();
      if (pos_ >= s_.size()) break;
      if (!Starts("<")) Fail("text outside the root element");
      if (SkipMarkup()) continue;
      if (root) Fail("a second root element <" + PeekName() + ">");
      root = ParseElement(0);
    }
    if (!root) Fail("no root element (empty or not XML)");
    return root;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw BadInputError(source_ + ": line " + std::to_string(line_) +
                        ": not well-formed XML: " + what);
  }
  bool Starts(const char* prefix) const {
    return s_.compare(pos_, std::char_traits<char>::length(prefix), prefix) == 0;
  }
  void Advance(size_t n) {
    for (size_t i = 0; i < n && pos_ < s_.size(); ++i) line_ += s_[pos_++] == '\n';
  }
  void SkipSpace() {
    while (pos_ < s_.size() && IsSpace(s_[pos_])) Advance(1);
  }
  void SkipPast(const char* terminator, const char* what) {
    const size_t end = s_.find(terminator, pos_);
    if (end == std::string::npos) Fail(std::string("unterminated ") + what);
    Advance(end + std::char_traits<char>::length(terminator) - pos_);
  }
  // Comments, processing instructions, DOCTYPE. True when one was skipped.
  bool SkipMarkup() {
    if (Starts("<!--")) {
      SkipPast("-->", "comment");
    } else if (Starts("<?")) {
      SkipPast("?>", "processing instruction");
    } else if (Starts("<!DOCTYPE")) {
      if (s_.find('[', pos_) < s_.find('>', pos_))
        Fail("DOCTYPE with an internal subset is not accepted");
      SkipPast(">", "DOCTYPE");
    } else {
      return false;
    }
    return true;
  }
  std::string PeekName() const {
    size_t p = pos_ + 1;
    while (p < s_.size() && IsNameChar(s_[p])) ++p;
    return s_.substr(pos_ + 1, p - pos_ - 1);
  }
  std::string Name() {
    const size_t start = pos_;
    while (pos_ < s_.size() && IsNameChar(s_[pos_])) Advance(1);
    if (pos_ == start) Fail("expected a name");
    return s_.substr(start, pos_ - start);
  }
  // Decodes entity and character references in s_[begin, end).
  std::string Decode(size_t begin, size_t end) {
    std::string out;
    out.reserve(end - begin);
    for (size_t i = begin; i < end; ++i) {
      if (s_[i] != '&') {
        out += s_[i];
        continue;
      }
      const size_t semi = s_.find(';', i);
      if (semi == std::string::npos || semi >= end || semi - i > 12) Fail("bad entity reference");
      const std::string ref = s_.substr(i + 1, semi - i - 1);
      if (ref == "lt")
        out += '<';
      else if (ref == "gt")
        out += '>';
      else if (ref == "amp")
        out += '&';
      else if (ref == "quot")
        out += '"';
      else if (ref == "apos")
        out += '\'';
      else if (ref.size() > 1 && ref[0] == '#') {
        uint32_t cp = 0;
        const bool hex = ref[1] == 'x';
        const size_t first = hex ? 2 : 1;
        if (first >= ref.size()) Fail("bad character reference &" + ref + ";");
        for (size_t k = first; k < ref.size(); ++k) {
          const char c = ref[k];
          int digit = -1;
          if (c >= '0' && c <= '9')
            digit = c - '0';
          else if (hex && c >= 'a' && c <= 'f')
            digit = c - 'a' + 10;
          else if (hex && c >= 'A' && c <= 'F')
            digit = c - 'A' + 10;
          if (digit < 0) Fail("bad character reference &" + ref + ";");
          cp = cp * (hex ? 16 : 10) + digit;
          if (cp > 0x10FFFF) Fail("character reference out of range");
        }
        AppendUtf8(out, cp);
      } else {
        Fail("unknown entity &" + ref + "; (only the five XML entities are accepted)");
      }
      i = semi;
    }
    return out;
  }

  std::unique_ptr<Element> ParseElement(int depth) {
    if (depth >= kMaxDepth) Fail("elements nested deeper than 256");
    auto element = std::make_unique<Element>();
    element->line = line_;
    Advance(1);  // '<'
    element->name = Name();
    while (true) {
      SkipSpace();
      if (pos_ >= s_.size()) Fail("unterminated start tag <" + element->name + ">");
      if (Starts("/>")) {
        Advance(2);
        return element;
      }
      if (s_[pos_] == '>') {
        Advance(1);
        break;
      }
      std::string key = Name();
      SkipSpace();
      if (pos_ >= s_.size() || s_[pos_] != '=') Fail("attribute " + key + " has no value");
      Advance(1);
      SkipSpace();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\''))
        Fail("attribute " + key + " is not quoted");
      const char quote = s_[pos_];
      Advance(1);
      const size_t end = s_.find(quote, pos_);
      if (end == std::string::npos) Fail("unterminated attribute " + key);
      std::string value = Decode(pos_, end);
      Advance(end + 1 - pos_);
      element->attributes.emplace_back(std::move(key), std::move(value));
    }
    // Content.
    while (true) {
      if (pos_ >= s_.size()) Fail("<" + element->name + "> is never closed");
      if (Starts("</")) {
        Advance(2);
        const std::string closing = Name();
        if (closing != element->name) {
          Fail("</" + closing + "> closes <" + element->name + ">");
        }
        SkipSpace();
        if (pos_ >= s_.size() || s_[pos_] != '>') Fail("bad end tag </" + closing);
        Advance(1);
        return element;
      }
      if (Starts("<![CDATA[")) {
        Advance(9);
        const size_t end = s_.find("]]>", pos_);
        if (end == std::string::npos) Fail("unterminated CDATA section");
        element->text.append(s_, pos_, end - pos_);
        Advance(end + 3 - pos_);
        continue;
      }
      if (s_[pos_] == '<') {
        if (SkipMarkup()) continue;
        element->children.push_back(ParseElement(depth + 1));
        continue;
      }
      const size_t end = std::min(s_.find('<', pos_), s_.size());
      element->text += Decode(pos_, end);
      Advance(end - pos_);
    }
  }

  const std::string& s_;
  const std::string& source_;
  size_t pos_ = 0;
  int line_ = 1;
};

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
  return Parser(text, source).Document();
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
