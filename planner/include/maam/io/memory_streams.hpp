// Stream buffers over text in memory without copying it: the writer appends into a reserved
// string, the re-readers read the same string back.
#pragma once

#include <streambuf>
#include <string>
#include <string_view>

namespace maam {

//! Output: appends to `text` (reserve it first), so the text is neither regrown nor copied.
class StringSink : public std::streambuf {
 public:
  explicit StringSink(std::string& text) : text_(text) {}

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    text_.append(s, std::size_t(n));
    return n;
  }
  int_type overflow(int_type c) override {
    if (!traits_type::eq_int_type(c, traits_type::eof())) text_.push_back(traits_type::to_char_type(c));
    return traits_type::not_eof(c);
  }

 private:
  std::string& text_;
};

//! Input: reads text it does not own; the text must outlive the stream.
class ViewSource : public std::streambuf {
 public:
  explicit ViewSource(std::string_view text) {
    char* begin = const_cast<char*>(text.data());  // read-only use: get area only
    setg(begin, begin, begin + text.size());
  }
};

}  // namespace maam
