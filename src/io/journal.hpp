#pragma once
/// @file
/// The journal of a resumable study (internal to src/io: `contrail
/// montecarlo` and `contrail sweep`). While a study writing folder OUT runs,
/// OUT.partial/ holds study.json (what the study is: its identity) and
/// journal.csv (a line per finished item, appended and flushed as each one
/// finishes), and optionally checkpoint files (binary, replaced atomically).
/// A study stopped by a signal, a kill or a lost machine is continued with
/// --resume OUT: the same study (equal identity) reads its journal and runs
/// only what is missing. The folder is removed once the study is complete.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace contrail::detail {

class StudyJournal {
 public:
  /// Opens the journal of the study `identity` (a text: JSON) writing
  /// `out_dir`. With `resume`, OUT.partial/ must hold an unfinished study with
  /// the same identity; without, there must be none. `command` ("sweep",
  /// "montecarlo") and `what` ("scenario, grid, --samples or --seed") word
  /// the messages. Throws a usage Error naming the folder and what to do.
  StudyJournal(const std::string& out_dir, const std::string& identity, bool resume, const std::string& command,
               const std::string& what);
  StudyJournal(const StudyJournal&) = delete;
  StudyJournal& operator=(const StudyJournal&) = delete;

  /// The whole lines journaled before (a resume), among the first `limit`
  /// bytes of the journal (default: all). The journal is cut to them: what
  /// follows (a last line cut off mid-way by a kill, lines past what a
  /// checkpoint covers) is dropped, and those items run again.
  std::vector<std::string> take_lines(std::size_t limit = static_cast<std::size_t>(-1));
  /// Appends one line (without its newline) and flushes it to the file.
  void append(const std::string& line);
  /// The journal's length in bytes (what a checkpoint covers).
  std::size_t bytes() const { return bytes_; }
  /// Replaces OUT.partial/NAME with `data` atomically (a temporary, then a rename).
  void write_checkpoint(const std::string& name, const std::string& data) const;
  /// The checkpoint's bytes, or empty when there is none.
  std::string read_checkpoint(const std::string& name) const;
  /// The study is complete: the journal folder is removed.
  void finish();
  /// The study did not start (a rank refused it): a journal this object
  /// created is removed (one resumed is kept as it was).
  void discard();
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_, command_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::size_t bytes_ = 0;
  bool created_ = false;
};

/// Removes the staging folders (OUT.tmp-PID, io/output.hpp) that writers
/// killed before their commit left next to `out_dir` (their process is gone).
void remove_stale_staging(const std::string& out_dir);

}  // namespace contrail::detail
