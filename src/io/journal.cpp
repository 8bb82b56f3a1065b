#include "io/journal.hpp"

#include <signal.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/io/output.hpp"

namespace contrail::detail {

namespace fs = std::filesystem;

StudyJournal::StudyJournal(const std::string& out_dir, const std::string& identity, bool resume,
                           const std::string& command, const std::string& what)
    : dir_(out_dir + ".partial"), command_(command), file_(nullptr, &std::fclose) {
  std::error_code ec;
  if (resume) {
    if (!fs::is_directory(dir_, ec))
      throw_usage(command + ": --resume " + out_dir + ": no unfinished study there (" + dir_ +
                  " does not exist: the study finished, or never started)");
    std::ifstream in(dir_ + "/study.json");
    std::stringstream before;
    before << in.rdbuf();
    if (!in) throw Error(ErrorKind::kIo, command + ": --resume: cannot read " + dir_ + "/study.json");
    if (before.str() != identity)
      throw_usage(command + ": --resume " + out_dir + ": the unfinished study there is of another " + what +
                  " (give the same arguments, or remove " + dir_ + ")");
    bytes_ = static_cast<std::size_t>(fs::file_size(dir_ + "/journal.csv", ec));
    if (ec) bytes_ = 0;
  } else {
    if (fs::exists(dir_, ec))
      throw_usage(command + ": " + dir_ + " holds an unfinished study: add --resume " + out_dir +
                  " to continue it, or remove it to start over");
    fs::create_directories(dir_, ec);
    if (ec) throw Error(ErrorKind::kIo, "cannot create " + dir_ + ": " + ec.message());
    created_ = true;
    write_text_file(dir_ + "/study.json", identity);
  }
  file_.reset(std::fopen((dir_ + "/journal.csv").c_str(), "a"));
  if (!file_) throw Error(ErrorKind::kIo, "cannot write " + dir_ + "/journal.csv");
}

std::vector<std::string> StudyJournal::take_lines(std::size_t limit) {
  std::vector<std::string> out;
  std::size_t used = 0;
  {
    std::ifstream in(dir_ + "/journal.csv", std::ios::binary);
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // no newline: cut off mid-line
      if (used + line.size() + 1 > limit) break;
      used += line.size() + 1;
      out.push_back(line);
    }
  }
  file_.reset();
  std::error_code ec;
  std::filesystem::resize_file(dir_ + "/journal.csv", used, ec);
  if (ec) throw Error(ErrorKind::kIo, "cannot write " + dir_ + "/journal.csv: " + ec.message());
  file_.reset(std::fopen((dir_ + "/journal.csv").c_str(), "a"));
  if (!file_) throw Error(ErrorKind::kIo, "cannot write " + dir_ + "/journal.csv");
  bytes_ = used;
  return out;
}

void StudyJournal::append(const std::string& line) {
  const std::string text = line + "\n";
  if (std::fwrite(text.data(), 1, text.size(), file_.get()) != text.size() || std::fflush(file_.get()) != 0)
    throw Error(ErrorKind::kIo, "cannot write " + dir_ + "/journal.csv");
  bytes_ += text.size();
}

void StudyJournal::write_checkpoint(const std::string& name, const std::string& data) const {
  const std::string tmp = dir_ + "/." + name + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    if (!out) throw Error(ErrorKind::kIo, "cannot write " + tmp);
  }
  std::error_code ec;
  fs::rename(tmp, dir_ + "/" + name, ec);
  if (ec) throw Error(ErrorKind::kIo, "cannot write " + dir_ + "/" + name + ": " + ec.message());
}

std::string StudyJournal::read_checkpoint(const std::string& name) const {
  std::ifstream in(dir_ + "/" + name, std::ios::binary);
  if (!in) return {};
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void StudyJournal::finish() {
  file_.reset();
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

void StudyJournal::discard() {
  if (created_) finish();
}

void remove_stale_staging(const std::string& out_dir) {
  std::error_code ec;
  const std::string prefix = fs::path(out_dir).filename().string() + ".tmp-";
  for (const auto& e : fs::directory_iterator(fs::absolute(out_dir).parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
  }
}

}  // namespace contrail::detail
