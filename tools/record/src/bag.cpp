#include "bag.hpp"

#include <filesystem>

namespace bftsmpc::record {

namespace {

/// Finalizes a prepared statement on every path.
struct Stmt {
  sqlite3_stmt* s = nullptr;
  ~Stmt() { sqlite3_finalize(s); }
};

constexpr const char* kSchema = R"sql(
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, type TEXT NOT NULL,
                    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL REFERENCES topics(id),
                      timestamp INTEGER NOT NULL, source_timestamp INTEGER NOT NULL,
                      writer TEXT NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages(timestamp ASC);
CREATE TABLE metadata(key TEXT PRIMARY KEY, value TEXT NOT NULL);
)sql";

}  // namespace

Error Bag::sql_error(const std::string& what) const {
  return make_error(path_ + ": " + what + ": " + sqlite3_errmsg(db_));
}

Status Bag::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    return make_error(path_ + ": " + msg);
  }
  return Ok{};
}

Result<std::unique_ptr<Bag>> Bag::create(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) return make_error("--out " + path + ": exists (a recording is never overwritten)");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return make_error("--out " + path + ": cannot create: " + msg);
  }
  std::unique_ptr<Bag> bag(new Bag(db, path));
  if (auto s = bag->exec(kSchema); !s) return s.error();
  // Like rosbag2's default: WAL journal, no fsync per transaction.
  if (auto s = bag->exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;"); !s) return s.error();
  return bag;
}

Result<std::unique_ptr<Bag>> Bag::open(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return make_error(path + ": no such recording file");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return make_error(path + ": cannot open: " + msg);
  }
  std::unique_ptr<Bag> bag(new Bag(db, path));
  Stmt st;
  if (sqlite3_prepare_v2(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name IN ('topics','messages')",
                         -1, &st.s, nullptr) != SQLITE_OK)
    return make_error(path + ": not a recording (not an SQLite database: " + sqlite3_errmsg(db) + ")");
  if (sqlite3_step(st.s) != SQLITE_ROW || sqlite3_column_int(st.s, 0) != 2)
    return make_error(path + ": not a recording (no topics and messages tables)");
  return bag;
}

Bag::~Bag() { sqlite3_close(db_); }

Result<int64_t> Bag::add_topic(const BagTopic& t) {
  Stmt st;
  if (sqlite3_prepare_v2(db_, "INSERT INTO topics(name, type, serialization_format, offered_qos_profiles) VALUES(?,?,?,?)",
                         -1, &st.s, nullptr) != SQLITE_OK)
    return sql_error("add topic " + t.name);
  sqlite3_bind_text(st.s, 1, t.name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, t.type.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 3, t.serialization_format.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 4, t.qos_profile.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) return sql_error("add topic " + t.name);
  return static_cast<int64_t>(sqlite3_last_insert_rowid(db_));
}

Status Bag::write(const std::vector<BagMessage>& messages) {
  if (messages.empty()) return Ok{};
  if (auto s = exec("BEGIN"); !s) return s;
  Stmt st;
  if (sqlite3_prepare_v2(db_, "INSERT INTO messages(topic_id, timestamp, source_timestamp, writer, data) VALUES(?,?,?,?,?)",
                         -1, &st.s, nullptr) != SQLITE_OK)
    return sql_error("write");
  for (const auto& m : messages) {
    sqlite3_bind_int64(st.s, 1, m.topic_id);
    sqlite3_bind_int64(st.s, 2, m.reception_ns);
    sqlite3_bind_int64(st.s, 3, m.source_ns);
    sqlite3_bind_text(st.s, 4, m.writer.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_blob(st.s, 5, m.data.data(), static_cast<int>(m.data.size()), SQLITE_TRANSIENT);
    if (sqlite3_step(st.s) != SQLITE_DONE) {
      auto e = sql_error("write");
      (void)exec("ROLLBACK");
      return e;
    }
    sqlite3_reset(st.s);
  }
  return exec("COMMIT");
}

Status Bag::set_metadata(const std::string& key, const std::string& value) {
  Stmt st;
  if (sqlite3_prepare_v2(db_, "INSERT OR REPLACE INTO metadata(key, value) VALUES(?,?)", -1, &st.s, nullptr) != SQLITE_OK)
    return sql_error("metadata " + key);
  sqlite3_bind_text(st.s, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, value.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) return sql_error("metadata " + key);
  return Ok{};
}

Result<std::vector<BagTopic>> Bag::topics() const {
  Stmt st;
  if (sqlite3_prepare_v2(db_, "SELECT id, name, type, serialization_format, offered_qos_profiles FROM topics ORDER BY id",
                         -1, &st.s, nullptr) != SQLITE_OK)
    return sql_error("topics");
  std::vector<BagTopic> out;
  int rc;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
    auto text = [&](int i) {
      const auto* p = sqlite3_column_text(st.s, i);
      return p ? std::string(reinterpret_cast<const char*>(p)) : std::string();
    };
    out.push_back({sqlite3_column_int64(st.s, 0), text(1), text(2), text(3), text(4)});
  }
  if (rc != SQLITE_DONE) return sql_error("topics");
  return out;
}

Result<std::string> Bag::metadata(const std::string& key) const {
  Stmt st;
  if (sqlite3_prepare_v2(db_, "SELECT value FROM metadata WHERE key = ?", -1, &st.s, nullptr) != SQLITE_OK)
    return sql_error("metadata");
  sqlite3_bind_text(st.s, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_ROW) return std::string();
  const auto* p = sqlite3_column_text(st.s, 0);
  return p ? std::string(reinterpret_cast<const char*>(p)) : std::string();
}

Status Bag::for_each_message(const std::vector<int64_t>& topic_ids,
                             const std::function<bool(const BagMessage&)>& f) const {
  std::string sql = "SELECT topic_id, timestamp, source_timestamp, writer, data FROM messages";
  if (!topic_ids.empty()) {
    sql += " WHERE topic_id IN (";
    for (size_t i = 0; i < topic_ids.size(); ++i) {
      if (i) sql += ',';
      sql += std::to_string(topic_ids[i]);
    }
    sql += ")";
  }
  sql += " ORDER BY timestamp, id";
  Stmt st;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st.s, nullptr) != SQLITE_OK) return sql_error("messages");
  int rc;
  BagMessage m;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
    m.topic_id = sqlite3_column_int64(st.s, 0);
    m.reception_ns = sqlite3_column_int64(st.s, 1);
    m.source_ns = sqlite3_column_int64(st.s, 2);
    const auto* w = sqlite3_column_text(st.s, 3);
    m.writer = w ? reinterpret_cast<const char*>(w) : "";
    const auto* d = static_cast<const uint8_t*>(sqlite3_column_blob(st.s, 4));
    m.data.assign(d, d + sqlite3_column_bytes(st.s, 4));
    if (!f(m)) return Ok{};
  }
  if (rc != SQLITE_DONE) return sql_error("messages");
  return Ok{};
}

Result<std::vector<std::pair<int64_t, int64_t>>> Bag::counts() const {
  Stmt st;
  if (sqlite3_prepare_v2(db_, "SELECT topic_id, count(*) FROM messages GROUP BY topic_id ORDER BY topic_id", -1, &st.s,
                         nullptr) != SQLITE_OK)
    return sql_error("counts");
  std::vector<std::pair<int64_t, int64_t>> out;
  int rc;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) out.emplace_back(sqlite3_column_int64(st.s, 0), sqlite3_column_int64(st.s, 1));
  if (rc != SQLITE_DONE) return sql_error("counts");
  return out;
}

}  // namespace bftsmpc::record
