// Stream buffers over text in memory without copying it: the writer appends into a reserved
// string, the re-readers read the same string back, or read each line as it is written.
#pragma once

#include <functional>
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

//! Output: hands the lines written to `lines` as soon as they are complete, several at a time
//! (each with its newline), and passes every byte on to `downstream` when there is one. finish()
//! hands over a last line without a newline. Only a line split across writes is copied.
class LineSink : public std::streambuf {
 public:
  explicit LineSink(std::function<void(std::string_view lines)> lines, std::streambuf* downstream = nullptr)
      : lines_(std::move(lines)), downstream_(downstream) {}

  void finish() {
    if (!partial_.empty()) lines_(partial_);
    partial_.clear();
  }

  //! Whether every byte reached the downstream buffer.
  bool passed_on() const { return !lost_; }

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (downstream_ && downstream_->sputn(s, n) != n) lost_ = true;
    std::string_view text(s, std::size_t(n));
    const std::size_t last_eol = text.rfind('\n');
    if (last_eol == std::string_view::npos) {
      partial_.append(text);
      return n;
    }
    std::string_view complete = text.substr(0, last_eol + 1);
    if (!partial_.empty()) {
      const std::size_t eol = complete.find('\n');
      partial_.append(complete.substr(0, eol + 1));
      lines_(partial_);
      partial_.clear();
      complete.remove_prefix(eol + 1);
    }
    if (!complete.empty()) lines_(complete);
    partial_.append(text.substr(last_eol + 1));
    return n;
  }
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    xsputn(&ch, 1);
    return c;
  }
  int sync() override { return downstream_ ? downstream_->pubsync() : 0; }

 private:
  std::function<void(std::string_view)> lines_;
  std::streambuf* downstream_;
  std::string partial_;
  bool lost_ = false;
};

//! Calls `line` for each line of `text` without its newline (a last one without a newline too).
template <typename Line>
void for_each_line(std::string_view text, Line&& line) {
  for (std::size_t pos = 0; pos < text.size();) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    line(text.substr(pos, eol - pos));
    pos = eol + 1;
  }
}

}  // namespace maam
