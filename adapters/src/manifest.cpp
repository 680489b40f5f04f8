#include "turnstyle/io/manifest.h"

#include "turnstyle/io/mesh_io.h"

namespace turnstyle::io {
namespace {

/// Splits one CSV record starting at `pos` (advanced past its line end) into fields.
Result<std::vector<std::string>> next_record(std::string_view text, std::size_t& pos, int line) {
  std::vector<std::string> fields(1);
  bool quoted = false, was_quoted = false;
  while (pos < text.size()) {
    const char c = text[pos++];
    if (quoted) {
      if (c == '"' && pos < text.size() && text[pos] == '"') {
        fields.back() += '"';
        ++pos;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
      continue;
    }
    if (c == '"' && fields.back().empty() && !was_quoted) {
      quoted = was_quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
      was_quoted = false;
    } else if (c == '\n') {
      break;
    } else if (c != '\r') {
      if (was_quoted) return Status(ErrorCode::kParseError, "manifest line " + std::to_string(line) + ": text after a closing quote");
      fields.back() += c;
    }
  }
  if (quoted) return Status(ErrorCode::kParseError, "manifest line " + std::to_string(line) + ": unterminated quote");
  return fields;
}

std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + '"';
}

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

}  // namespace

Result<std::vector<ManifestEntry>> parse_manifest(std::string_view text, const std::filesystem::path& folder) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // a UTF-8 byte-order mark
  std::size_t pos = 0;
  int line = 1;
  TS_ASSIGN_OR_RETURN(std::vector<std::string> header, next_record(text, pos, line));
  for (auto& h : header) h = trim(h);
  if (header != std::vector<std::string>{"path", "style", "function"}) {
    return Status(ErrorCode::kParseError, "manifest line 1: the header must be 'path,style,function'");
  }
  std::vector<ManifestEntry> entries;
  while (pos < text.size()) {
    ++line;
    TS_ASSIGN_OR_RETURN(std::vector<std::string> fields, next_record(text, pos, line));
    if (fields.size() == 1 && trim(fields[0]).empty()) continue;  // blank line
    if (fields.size() != 3) {
      return Status(ErrorCode::kParseError, "manifest line " + std::to_string(line) + ": " + std::to_string(fields.size()) +
                                                " fields, expected 3 (path,style,function)");
    }
    ManifestEntry e;
    e.path = trim(fields[0]);
    e.style = trim(fields[1]);
    e.function = trim(fields[2]);
    e.line = line;
    if (e.path.empty()) return Status(ErrorCode::kParseError, "manifest line " + std::to_string(line) + ": empty path");
    const std::filesystem::path p(e.path);
    e.file = p.is_absolute() ? p : folder / p;
    entries.push_back(std::move(e));
  }
  return entries;
}

Result<std::vector<ManifestEntry>> read_manifest(const std::filesystem::path& file) {
  TS_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes, read_file_bytes(file, std::size_t{64} << 20));
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  auto entries = parse_manifest(text, file.parent_path());
  if (!entries.ok()) return entries.status().with_context(file.string());
  return entries;
}

std::string format_manifest(const std::vector<ManifestEntry>& entries) {
  std::string out = "path,style,function\n";
  for (const ManifestEntry& e : entries) out += quote(e.path) + ',' + quote(e.style) + ',' + quote(e.function) + '\n';
  return out;
}

std::string library_source(const std::filesystem::path& file) {
  std::error_code ec;
  const std::filesystem::path a = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
  return ec ? file.string() : a.string();
}

}  // namespace turnstyle::io
