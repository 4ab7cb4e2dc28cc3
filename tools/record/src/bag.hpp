#pragma once
// The recording file of `bftsmpc record` / `bftsmpc replay` (docs/record.md): one SQLite database
// (Debian's libsqlite3) in the layout of rosbag2's sqlite3 storage, a `topics` table and a
// `messages` table, with the writer and both timestamps added to every message:
//
//   topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE, type TEXT, serialization_format TEXT,
//          offered_qos_profiles TEXT)
//   messages(id INTEGER PRIMARY KEY, topic_id INTEGER REFERENCES topics(id),
//            timestamp INTEGER  -- reception, UNIX ns (rosbag2's column)
//            source_timestamp INTEGER  -- the DDS source timestamp the writer set, UNIX ns
//            writer TEXT  -- GUID of the writer (transport::guid_text)
//            data BLOB)  -- the sample, serialization_format "cbor" (see below)
//   metadata(key TEXT PRIMARY KEY, value TEXT)  -- domain, transport, start/end, bftsmpc version
//
// Payload: CBOR (RFC 8949) of the sample's JSON form (the generated msg_json of every IDL type,
// doubles bit-exact), not the XCDR1 bytes of the wire: the transport hands out typed samples
// only, never the vendor's serialized buffer, and CBOR needs no second IDL codec here.
//
// Thread-safety: a Bag is used from one thread.

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::record {

struct BagTopic {
  int64_t id = 0;
  std::string name;
  std::string type;                  ///< DDS type name
  std::string serialization_format;  ///< "cbor"
  std::string qos_profile;           ///< the topic's profile of topics.hpp
};

struct BagMessage {
  int64_t topic_id = 0;
  int64_t reception_ns = 0;
  int64_t source_ns = 0;
  std::string writer;
  std::vector<uint8_t> data;
};

inline constexpr const char* kSerializationFormat = "cbor";

class Bag {
 public:
  /// Creates a new file (error if it exists: a recording is never overwritten) with the tables.
  static Result<std::unique_ptr<Bag>> create(const std::string& path);
  /// Opens an existing recording read-only. Error: missing file, not SQLite, no topics/messages table.
  static Result<std::unique_ptr<Bag>> open(const std::string& path);
  ~Bag();
  Bag(const Bag&) = delete;
  Bag& operator=(const Bag&) = delete;

  /// Adds a topic; returns its id.
  Result<int64_t> add_topic(const BagTopic& topic);
  /// Writes messages in one transaction.
  Status write(const std::vector<BagMessage>& messages);
  Status set_metadata(const std::string& key, const std::string& value);

  Result<std::vector<BagTopic>> topics() const;
  Result<std::string> metadata(const std::string& key) const;
  /// Messages of the given topic ids (all if empty) in reception order; f returns false to stop.
  Status for_each_message(const std::vector<int64_t>& topic_ids, const std::function<bool(const BagMessage&)>& f) const;
  /// Messages per topic id.
  Result<std::vector<std::pair<int64_t, int64_t>>> counts() const;

 private:
  Bag(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  Status exec(const std::string& sql) const;
  Error sql_error(const std::string& what) const;

  sqlite3* db_;
  std::string path_;
};

}  // namespace bftsmpc::record
