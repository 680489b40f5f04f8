#include "turnstyle/bridge/session.h"

#include <algorithm>

#include "turnstyle/base/checksum.h"

namespace turnstyle::bridge {

ScanSender::ScanSender(SenderOptions options) : options_(options) {
  options_.chunk_bytes = std::clamp<std::size_t>(options_.chunk_bytes, 1, kMaxChunkBytes);
}

void ScanSender::enqueue(std::uint64_t scan_id, PayloadFormat format, std::vector<std::uint8_t> payload, std::uint64_t group) {
  const Digest d = sha256(payload);
  Scan scan{scan_id, format, std::move(payload), d};
  scan.group = group;
  queue_.push_back(std::move(scan));
}

void ScanSender::end_group(std::uint64_t group, std::string name) {
  Scan end{group, PayloadFormat::kAuto, {}, {}};
  end.group_end = true;
  end.name = std::move(name);
  for (const Scan& s : queue_) end.declared_scans += !s.group_end && s.group == group;
  queue_.push_back(std::move(end));
}

const ScanSender::Scan* ScanSender::find(std::uint64_t id, bool group_end) const {
  for (const Scan& s : queue_) {
    if (s.id == id && s.group_end == group_end) return &s;
  }
  return nullptr;
}

ScanOutcome ScanSender::outcome(std::uint64_t scan_id) const {
  const Scan* s = find(scan_id, false);
  return s ? s->outcome : ScanOutcome::kPending;
}

ScanOutcome ScanSender::group_outcome(std::uint64_t group) const {
  const Scan* s = find(group, true);
  return s ? s->outcome : ScanOutcome::kPending;
}

std::string ScanSender::failure(std::uint64_t scan_id) const {
  const Scan* s = find(scan_id, false);
  return s ? s->failure : std::string();
}

std::string ScanSender::group_failure(std::uint64_t group) const {
  const Scan* s = find(group, true);
  return s ? s->failure : std::string();
}

void ScanSender::finish(ScanOutcome outcome, std::string why) {
  queue_[current_].outcome = outcome;
  queue_[current_].failure = std::move(why);
  ++current_;
  phase_ = Phase::kBegin;
  offset_ = 0;
  in_flight_.reset();
  need_send_ = true;
}

void ScanSender::start_frame(FrameType type, std::vector<std::uint8_t> payload) {
  Frame frame{type, next_sequence_++, std::move(payload)};
  // Every frame this sender builds fits (chunks are clamped to kMaxChunkBytes, names to 255
  // bytes); should one not, its scan fails with the reason instead of throwing.
  auto bytes = encode_frame(frame);
  if (!bytes.ok()) return finish(ScanOutcome::kFailed, bytes.status().to_string());
  in_flight_ = std::move(frame);
  in_flight_bytes_ = std::move(bytes).value();
  attempts_ = 0;
  storage_refused_ = false;
  waited_ = options_.timeout_steps;  // send at once
}

void ScanSender::send_next() {
  const Scan& s = queue_[current_];
  if (s.group_end) {
    if (version_ < 2) return finish(ScanOutcome::kFailed, "the host speaks protocol version 1, which has no groups");
    return start_frame(FrameType::kGroupEnd, encode(GroupEnd{s.id, s.declared_scans, s.name}));
  }
  switch (phase_) {
    case Phase::kBegin: {
      const std::uint64_t group = version_ >= 2 ? s.group : 0;
      start_frame(FrameType::kScanBegin, encode(ScanBegin{s.id, s.format, s.payload.size(), s.digest, group}, version_));
      break;
    }
    case Phase::kChunks: {
      const std::size_t n = std::min<std::size_t>(options_.chunk_bytes, s.payload.size() - offset_);
      ScanChunk c{s.id, offset_, std::vector<std::uint8_t>(s.payload.begin() + static_cast<std::ptrdiff_t>(offset_),
                                                           s.payload.begin() + static_cast<std::ptrdiff_t>(offset_ + n))};
      start_frame(FrameType::kScanChunk, encode(c));
      break;
    }
    case Phase::kEnd: start_frame(FrameType::kScanEnd, encode_scan_end(s.id)); break;
  }
}

void ScanSender::handle(const Frame& f) {
  if (f.type == FrameType::kHello) {
    auto h = decode_hello(f.payload);
    if (!h.ok() || version_ != 0) return;
    const std::uint16_t highest = std::min(h->highest, options_.highest_version);
    version_ = highest >= std::max<std::uint16_t>(h->lowest, kLowestSessionVersion) ? highest : 1;
    return;
  }
  if (f.type == FrameType::kResult) {
    if (auto r = decode_result(f.payload); r.ok()) results_[r->scan_id] = r->json;
    return;
  }
  if (f.type == FrameType::kError) {
    if (auto e = decode_error(f.payload); e.ok()) host_error_ = e->message;
    return;
  }
  if (f.type == FrameType::kAck && pings_ > 0) {
    if (auto a = decode_ack(f.payload); a.ok() && a->sequence == ping_sequence_ && a->scan_id == 0) {
      unanswered_pings_ = 0;
      return;
    }
  }
  if (idle() || !in_flight_) return;
  const Scan& s = queue_[current_];
  if (f.type == FrameType::kAck) {
    auto a = decode_ack(f.payload);
    if (!a.ok() || a->sequence != in_flight_->sequence || a->scan_id != s.id) return;  // stale or foreign
    if (a->stored) return finish(ScanOutcome::kStored);
    offset_ = std::min<std::uint64_t>(a->next_offset, s.payload.size());
    phase_ = offset_ >= s.payload.size() ? Phase::kEnd : Phase::kChunks;
    need_send_ = true;
  } else if (f.type == FrameType::kNack) {
    auto n = decode_nack(f.payload);
    if (!n.ok() || n->sequence != in_flight_->sequence || n->scan_id != s.id) return;
    switch (n->reason) {
      case NackReason::kTooLarge: return finish(ScanOutcome::kFailed, "the host refused the scan as too large");
      case NackReason::kUnknownScan: phase_ = Phase::kBegin, offset_ = 0; break;
      case NackReason::kChecksum: phase_ = Phase::kChunks, offset_ = 0; break;
      case NackReason::kGap: offset_ = std::min<std::uint64_t>(n->next_offset, s.payload.size()); phase_ = Phase::kChunks; break;
      case NackReason::kBusy: attempts_ = 0; return;  // the host is alive but full: resend after the timeout
      case NackReason::kStorage: storage_refused_ = true; return;  // resend after the timeout, attempts counted
      case NackReason::kIdInUse:
        if (s.group_end) return finish(ScanOutcome::kFailed, "the host already ended group " + std::to_string(s.id) + " otherwise");
        return finish(ScanOutcome::kFailed, "the host already stored another scan under id " + std::to_string(s.id) + ": it needs a new id");
    }
    if (phase_ == Phase::kChunks && offset_ >= s.payload.size()) phase_ = Phase::kEnd;
    need_send_ = true;
  }
}

bool ScanSender::negotiate(Link& link) {
  if (version_ != 0) return true;
  if (++hello_waited_ < options_.timeout_steps && hello_attempts_ > 0) return false;
  if (hello_attempts_ >= options_.max_attempts) {
    version_ = 1;  // a host that never answers HELLO is taken for one of version 1
    return true;
  }
  hello_sequence_ = next_sequence_++;
  if (auto hello = encode_frame(Frame{FrameType::kHello, hello_sequence_, encode(Hello{kLowestSessionVersion, options_.highest_version,
                                                                                      static_cast<std::uint32_t>(kMaxChunkBytes), "turnstyle-sim"})});
      hello.ok()) {
    link.send(*hello).ok();  // lost: resent after the timeout
  }
  ++hello_attempts_;
  hello_waited_ = 0;
  return false;
}

void ScanSender::poll(Link& link) {
  while (true) {
    auto packet = link.receive();
    if (!packet.ok()) {
      link_down_ = true;
      break;
    }
    if (!packet->has_value()) break;
    if (!reader_.push(**packet).ok()) reader_.clear();
    while (auto f = reader_.next()) handle(*f);
    reader_.end_transfer();
  }
  if (!idle() && !negotiate(link)) return;
  if (idle()) {
    // Keep-alive: an idle scanner PINGs; the host ACKs the PING's sequence number.
    if (options_.ping_steps <= 0 || ++idle_steps_ < options_.ping_steps) return;
    idle_steps_ = 0;
    ping_sequence_ = next_sequence_++;
    if (auto ping = encode_frame(Frame{FrameType::kPing, ping_sequence_, {}}); ping.ok() && !link.send(*ping).ok()) link_down_ = true;
    ++pings_;
    ++unanswered_pings_;
    return;
  }
  if (need_send_) {
    need_send_ = false;
    send_next();
  }
  if (!in_flight_) return;  // finished without a frame (a group end a version-1 host cannot take)
  if (++waited_ < options_.timeout_steps) return;
  if (attempts_ >= options_.max_attempts) {
    if (storage_refused_) {
      storage_refused_ = false;
      return finish(ScanOutcome::kFailed, "the host could not store it (" + (host_error_.empty() ? std::string("its journal failed") : host_error_) +
                                              ") after " + std::to_string(attempts_) + " attempts");
    }
    return finish(ScanOutcome::kFailed, "no answer after " + std::to_string(attempts_) + " attempts of " + frame_type_name(in_flight_->type));
  }
  const Status sent = link.send(in_flight_bytes_);
  ++attempts_;
  waited_ = 0;
  if (!sent.ok()) {
    link_down_ = true;
    return;
  }
  if (link_down_) {
    // Reconnected: ask the host where this scan stands before sending more of it.
    link_down_ = false;
    reader_.clear();
    if (in_flight_->type != FrameType::kScanBegin) {
      phase_ = Phase::kBegin;
      send_next();
      if (in_flight_) link.send(in_flight_bytes_).ok();
      ++attempts_;
    }
  }
}

ScanReceiver::ScanReceiver(Journal& journal, ScanHandler on_scan, ReceiverOptions options, GroupEndHandler on_group_end)
    : journal_(journal), on_scan_(std::move(on_scan)), options_(std::move(options)), on_group_end_(std::move(on_group_end)) {}

Status ScanReceiver::end_group(const JournalGroupEnd& end) {
  if (end.group == 0) return Status(ErrorCode::kInvalidArgument, "group 0 is no group");
  if (const JournalGroupEnd* stored = journal_.group_end_of(end.group)) {
    if (stored->name == end.name.substr(0, kMaxGroupNameBytes) && stored->declared_scans == end.declared_scans) return Status();  // a repeat
    return Status(ErrorCode::kInvalidArgument, "group " + std::to_string(end.group) + " already ended with another name or scan count");
  }
  if (Status s = journal_.append_group_end(end); !s.ok()) {
    storage_error_ = s;
    ++refused_storage_;
    return s;
  }
  if (on_group_end_) on_group_end_(*journal_.group_end_of(end.group));
  return Status();
}

void ScanReceiver::send_result(Link& link, std::uint64_t scan_id, std::string json) {
  reply(link, FrameType::kResult, encode(ScanResult{scan_id, std::move(json)}));
}

void ScanReceiver::reply(Link& link, FrameType type, std::vector<std::uint8_t> payload) {
  auto bytes = encode_frame(Frame{type, next_sequence_++, std::move(payload)});
  if (bytes.ok()) link.send(*bytes).ok();  // a lost reply is recovered by the sender's resend
}

Status ScanReceiver::handle(const Frame& f, Link& link) {
  auto ack = [&](std::uint64_t id, std::uint64_t next, bool stored) { reply(link, FrameType::kAck, encode(Ack{f.sequence, id, next, stored})); };
  auto nack = [&](std::uint64_t id, std::uint64_t next, NackReason r) { reply(link, FrameType::kNack, encode(Nack{f.sequence, id, next, r})); };
  switch (f.type) {
    case FrameType::kHello: {
      // The session speaks the highest version both ends have; the answer lists ours.
      if (auto h = decode_hello(f.payload); h.ok()) {
        const std::uint16_t highest = std::min(h->highest, kHighestSessionVersion);
        version_ = highest >= std::max(h->lowest, kLowestSessionVersion) ? highest : 1;
      }
      reply(link, FrameType::kHello, encode(Hello{kLowestSessionVersion, kHighestSessionVersion, kMaxChunkBytes, "turnstyle"}));
      break;
    }
    case FrameType::kGroupEnd: {
      auto g = decode_group_end(f.payload);
      if (!g.ok()) break;
      const Status s = end_group(JournalGroupEnd{g->group, g->name, g->declared_scans, 0});
      if (s.ok()) return ack(g->group, 0, true), Status();
      reply(link, FrameType::kError, encode(ErrorReport{static_cast<std::uint32_t>(s.code()), s.message()}));
      return nack(g->group, 0, s.code() == ErrorCode::kInvalidArgument ? NackReason::kIdInUse : NackReason::kStorage), Status();
    }
    case FrameType::kPing: ack(0, 0, false); break;
    case FrameType::kScanBegin: {
      auto b = decode_scan_begin(f.payload);
      if (!b.ok()) break;
      if (const Digest* stored = journal_.digest_of(b->scan_id)) {
        if (*stored == b->sha256) return ack(b->scan_id, b->total_size, true), Status();  // a resend: already ours
        // Another payload under a stored id: never acknowledged as the stored one.
        ++refused_id_in_use_;
        reply(link, FrameType::kError,
              encode(ErrorReport{static_cast<std::uint32_t>(ErrorCode::kInvalidArgument),
                                 "scan id " + std::to_string(b->scan_id) + " is already stored with another payload; send it under a new id"}));
        return nack(b->scan_id, 0, NackReason::kIdInUse), Status();
      }
      if (b->total_size > options_.limits.max_input_bytes) return nack(b->scan_id, 0, NackReason::kTooLarge), Status();
      auto it = open_.find(b->scan_id);
      if (it != open_.end() && (it->second.begin.total_size != b->total_size || it->second.begin.sha256 != b->sha256)) {
        open_.erase(it);  // a different payload under the same id: start over
        it = open_.end();
      }
      if (it == open_.end()) {
        // Back-pressure: a new scan waits while the host's processing queue is full.
        if (options_.has_room && !options_.has_room()) return ++refused_busy_, nack(b->scan_id, 0, NackReason::kBusy), Status();
        if (open_.size() >= options_.max_open_scans) open_.erase(open_.begin());  // the oldest is abandoned
        it = open_.emplace(b->scan_id, Partial{*b, {}}).first;
      }
      ack(b->scan_id, it->second.data.size(), false);
      break;
    }
    case FrameType::kScanChunk: {
      auto c = decode_scan_chunk(f.payload);
      if (!c.ok()) break;
      if (journal_.contains(c->scan_id)) return ack(c->scan_id, 0, true), Status();
      auto it = open_.find(c->scan_id);
      if (it == open_.end()) return nack(c->scan_id, 0, NackReason::kUnknownScan), Status();
      Partial& p = it->second;
      const std::uint64_t have = p.data.size();
      if (c->offset > have) return nack(c->scan_id, have, NackReason::kGap), Status();
      if (c->offset == have) {
        if (have + c->data.size() > p.begin.total_size) return nack(c->scan_id, have, NackReason::kGap), Status();
        p.data.insert(p.data.end(), c->data.begin(), c->data.end());
      }
      ack(c->scan_id, p.data.size(), false);
      break;
    }
    case FrameType::kScanEnd: {
      auto id = decode_scan_end(f.payload);
      if (!id.ok()) break;
      if (journal_.contains(*id)) return ack(*id, 0, true), Status();
      auto it = open_.find(*id);
      if (it == open_.end()) return nack(*id, 0, NackReason::kUnknownScan), Status();
      Partial& p = it->second;
      if (p.data.size() != p.begin.total_size) return nack(*id, p.data.size(), NackReason::kGap), Status();
      if (sha256(p.data) != p.begin.sha256) {
        p.data.clear();
        return nack(*id, 0, NackReason::kChecksum), Status();
      }
      if (options_.has_room && !options_.has_room()) {
        return ++refused_busy_, nack(*id, p.data.size(), NackReason::kBusy), Status();  // END again later
      }
      // Journal (synced) first; only then is the scan acknowledged as ours. A scan the journal
      // cannot take (disk full, I/O error) is not acknowledged: the sender keeps it and may
      // resend it; what is already stored goes on being processed.
      const std::uint64_t group = p.begin.group != 0 ? p.begin.group : host_group_;
      if (Status s = journal_.append(*id, p.begin.format, p.data, &p.begin.sha256, group); !s.ok()) {
        storage_error_ = s;
        ++refused_storage_;
        reply(link, FrameType::kError, encode(ErrorReport{static_cast<std::uint32_t>(s.code()), s.message()}));
        return nack(*id, p.data.size(), NackReason::kStorage), Status();
      }
      ++stored_;
      JournalRecord record{*id, p.begin.format, p.begin.sha256, std::move(p.data), 0, group};
      open_.erase(it);
      ack(*id, record.payload.size(), true);
      if (on_scan_) {
        std::string json = on_scan_(record);
        if (!json.empty()) reply(link, FrameType::kResult, encode(ScanResult{*id, std::move(json)}));
      }
      break;
    }
    default: break;  // ACK, NACK, RESULT, ERROR are not for the host
  }
  return Status();
}

Status ScanReceiver::poll(Link& link) {
  while (true) {
    auto packet = link.receive();
    if (!packet.ok() || !packet->has_value()) return Status();
    if (!reader_.push(**packet).ok()) reader_.clear();
    while (auto f = reader_.next()) TS_RETURN_IF_ERROR(handle(*f, link));
    reader_.end_transfer();
  }
}

}  // namespace turnstyle::bridge
