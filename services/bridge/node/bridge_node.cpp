#include "bridge_node.hpp"

#include "raw_reader.hpp"
#include "ros_sources.hpp"
#include "trustfly/bridge/cdr_messages.hpp"
#include "trustfly/bridge/ros2_schemas.hpp"
#include "trustfly/bridge/station_files.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/dds/topics.hpp"

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace trustfly::bridge {

namespace fdds = eprosima::fastdds::dds;
using WsServer = websocketpp::server<websocketpp::config::asio>;

namespace {

// The whole file, or nullopt when it cannot be read.
std::optional<std::string> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream out;
  out << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return out.str();
}

std::uint64_t wallClockNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace

struct BridgeNode::Impl {
  struct Source {
    std::string ros_name, dds_name, dds_type, intent;
    std::uint32_t max_size;
  };

  BridgeNodeOptions options;
  dds::ParticipantOptions participant_options;
  std::unique_ptr<dds::Participant> participant;
  std::vector<Channel> channels;
  std::vector<Source> sources;  // same order and ids (index + 1) as channels
  std::unique_ptr<BridgeCore> core;
  std::vector<std::unique_ptr<RawReader>> readers;
  std::unique_ptr<dds::Writer<geometry_msgs::msg::TwistPubSubType>> cmd_vel;

  WsServer server;
  int port{0};
  std::map<websocketpp::connection_hdl, ClientId, std::owner_less<websocketpp::connection_hdl>>
      clients;  // socket thread only
  std::unique_ptr<asio::steady_timer> flush_timer;
  std::thread thread;
  std::atomic<bool> flush_posted{false};
  std::atomic<bool> running{false};
  std::atomic<std::uint64_t> clock_ns{0};
  std::atomic<bool> have_clock{false};
  std::atomic<std::size_t> client_count{0};
  std::atomic<std::uint64_t> frames_sent{0}, handshakes_refused{0}, cmd_vel_written{0},
      cmd_vel_write_failed{0}, clock_malformed{0}, http_requests{0}, http_not_found{0};
  mutable std::mutex failure_mutex;
  std::string failure;

  void addSource(const RosSource& source) {
    const auto id = static_cast<std::uint32_t>(channels.size() + 1);
    channels.push_back(
        Channel{id, source.ros_name, "cdr", source.ros_type, "ros2msg", source.schema});
    sources.push_back(Source{source.ros_name, source.dds_name, source.dds_type, source.intent,
                             source.max_size});
  }

  void setFailure(const std::string& what) {
    std::lock_guard<std::mutex> lock(failure_mutex);
    if (failure.empty()) failure = what;
  }

  std::uint64_t timestampNs() const {
    return have_clock.load() ? clock_ns.load() : wallClockNs();
  }

  // From DDS threads: wake the socket thread once per burst.
  void requestFlush() {
    if (running.load() && !flush_posted.exchange(true)) {
      asio::post(server.get_io_service(), [this] {
        flush_posted.store(false);
        flushAll();
      });
    }
  }

  // Socket thread: move queued frames to each client while its socket buffer has room.
  void flushAll() {
    for (const auto& [hdl, id] : clients) flush(hdl, id);
  }
  void flush(const websocketpp::connection_hdl& hdl, ClientId id) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = server.get_con_from_hdl(hdl, ec);
    if (ec || con->get_state() != websocketpp::session::state::open) return;
    while (con->get_buffered_amount() < options.socket_buffer_bytes) {
      std::optional<OutgoingFrame> frame = core->pop(id);
      if (!frame) return;
      const auto opcode = frame->binary ? websocketpp::frame::opcode::binary
                                        : websocketpp::frame::opcode::text;
      if (con->send(frame->bytes, opcode)) return;  // an error code: the connection is closing
      frames_sent.fetch_add(1);
    }
  }

  void armFlushTimer() {
    flush_timer->expires_after(std::chrono::milliseconds(10));
    flush_timer->async_wait([this](const asio::error_code& ec) {
      if (ec || !running.load()) return;
      flushAll();
      armFlushTimer();
    });
  }

  void onSample(std::size_t index, const std::vector<std::uint8_t>& bytes) {
    const std::uint32_t channel = static_cast<std::uint32_t>(index + 1);
    if (sources[index].ros_name == dds::topics::kClock.ros_name) {
      const auto ns = decodeClockCdr(
          std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
      if (ns) {
        clock_ns.store(*ns);
        have_clock.store(true);
        core->publishTime(*ns);
      } else {
        clock_malformed.fetch_add(1);
      }
    }
    core->publish(channel, timestampNs(), bytes.data(), bytes.size());
    if (client_count.load() > 0) requestFlush();
  }

  void onClientPublish(const ClientPublish& p) {
    if (!cmd_vel) return;  // never: the core refuses every advertisement without publishing
    geometry_msgs::msg::Twist twist;
    twist.linear().x(p.twist.linear_x);
    twist.linear().y(p.twist.linear_y);
    twist.linear().z(p.twist.linear_z);
    twist.angular().x(p.twist.angular_x);
    twist.angular().y(p.twist.angular_y);
    twist.angular().z(p.twist.angular_z);
    if (cmd_vel->write(twist)) {
      cmd_vel_written.fetch_add(1);
    } else {
      cmd_vel_write_failed.fetch_add(1);
    }
  }

  // A plain HTTP request (no WebSocket upgrade), on the socket thread: the station's files for
  // GET, 404 for every other target, 405 for other methods.
  void serveHttp(websocketpp::connection_hdl hdl) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = server.get_con_from_hdl(hdl, ec);
    if (ec) return;
    http_requests.fetch_add(1);
    con->append_header("Cache-Control", "no-cache");
    con->append_header("X-Content-Type-Options", "nosniff");
    if (con->get_request().get_method() != "GET") {
      con->set_status(websocketpp::http::status_code::method_not_allowed);
      con->append_header("Allow", "GET");
      con->set_body("trustfly-bridge: GET only\n");
      return;
    }
    const std::string target = con->get_resource();
    std::optional<std::string> body;
    std::string type;
    if (!options.station_info.empty() &&
        target.substr(0, target.find_first_of("?#")) == "/station.json") {
      body = readFile(options.station_info);
      type = "application/json";
    } else if (!options.station_dir.empty()) {
      if (const auto file = resolveStationFile(options.station_dir, target)) {
        body = readFile(file->path.string());
        type = file->content_type;
      }
    }
    if (!body) {
      http_not_found.fetch_add(1);
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain; charset=utf-8");
      con->set_body("not found\n");
      return;
    }
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", type);
    con->set_body(std::move(*body));
  }

  void setUpServer() {
    server.clear_access_channels(websocketpp::log::alevel::all);
    server.clear_error_channels(websocketpp::log::elevel::all);
    server.set_error_channels(websocketpp::log::elevel::fatal);
    server.init_asio();
    server.set_reuse_addr(true);
    server.set_max_message_size(1u << 20);  // client messages are small: ops and Twists
    server.set_validate_handler([this](websocketpp::connection_hdl hdl) {
      websocketpp::lib::error_code ec;
      WsServer::connection_ptr con = server.get_con_from_hdl(hdl, ec);
      if (ec) return false;
      const auto& wanted = con->get_requested_subprotocols();
      if (std::find(wanted.begin(), wanted.end(), kSubprotocol) == wanted.end()) {
        handshakes_refused.fetch_add(1);
        con->set_status(websocketpp::http::status_code::bad_request);
        con->set_body(std::string("trustfly-bridge speaks the WebSocket subprotocol ") +
                      kSubprotocol + " only\n");
        return false;
      }
      con->select_subprotocol(kSubprotocol, ec);
      return !ec;
    });
    server.set_http_handler([this](websocketpp::connection_hdl hdl) { serveHttp(hdl); });
    server.set_open_handler([this](websocketpp::connection_hdl hdl) {
      const ClientId id = core->connect();
      clients[hdl] = id;
      client_count.store(clients.size());
      flush(hdl, id);
    });
    const auto closed = [this](websocketpp::connection_hdl hdl) {
      const auto it = clients.find(hdl);
      if (it == clients.end()) return;
      core->disconnect(it->second);
      clients.erase(it);
      client_count.store(clients.size());
    };
    server.set_close_handler(closed);
    server.set_fail_handler(closed);
    server.set_message_handler([this](websocketpp::connection_hdl hdl, WsServer::message_ptr msg) {
      const auto it = clients.find(hdl);
      if (it == clients.end()) return;
      if (msg->get_opcode() == websocketpp::frame::opcode::text) {
        core->onText(it->second, msg->get_payload());
      } else if (const auto publish = core->onBinary(it->second, msg->get_payload())) {
        onClientPublish(*publish);
      }
      flush(hdl, it->second);
    });
  }

  void listen() {
    asio::error_code aec;
    const asio::ip::address address = asio::ip::make_address(options.address, aec);
    if (aec) {
      throw std::invalid_argument("--address '" + options.address + "' is not an IP address");
    }
    std::string last_error;
    for (int k = 0; k < options.port_attempts; ++k) {
      const int p = options.port + k;
      if (p > 65535) break;
      websocketpp::lib::error_code ec;
      server.listen(asio::ip::tcp::endpoint(address, static_cast<unsigned short>(p)), ec);
      if (!ec) {
        asio::error_code lec;
        port = server.get_local_endpoint(lec).port();
        if (lec) port = p;
        return;
      }
      last_error = ec.message();
    }
    throw std::runtime_error("cannot listen on " + options.address + " ports " +
                             std::to_string(options.port) + "-" +
                             std::to_string(std::min(options.port + options.port_attempts - 1, 65535)) +
                             ": " + last_error);
  }
};

BridgeNode::BridgeNode(const BridgeNodeOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  namespace t = dds::topics;
  // Every ROS-facing topic of the registry with a standard ROS 2 type (README "Topics").
  for (const RosSource& source : rosFacingSources()) m.addSource(source);

  BridgeConfig config;
  config.session_id = std::to_string(wallClockNs());
  config.queue = options.queue;
  if (!options.client_publish) config.publishable.clear();
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    if (m.sources[i].intent == "latched") config.latched_channels.push_back(m.channels[i].id);
  }
  m.core = std::make_unique<BridgeCore>(config, m.channels);

  m.setUpServer();
  m.listen();  // before DDS: a port problem is reported without waiting for discovery

  dds::ParticipantOptions po = dds::ParticipantOptions::named("trustfly-bridge");
  po.domain_id = options.domain_id;
  m.participant = std::make_unique<dds::Participant>(po);
  if (options.client_publish) {
    m.cmd_vel = std::make_unique<dds::Writer<geometry_msgs::msg::TwistPubSubType>>(
        *m.participant, t::kCmdVel);
  }
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    const Impl::Source& s = m.sources[i];
    m.readers.push_back(std::make_unique<RawReader>(
        *m.participant, s.dds_name, s.dds_type, s.max_size, s.intent + "_reader",
        [this, i](const std::vector<std::uint8_t>& bytes) { impl_->onSample(i, bytes); }));
  }
}

BridgeNode::~BridgeNode() {
  stop();
  impl_->readers.clear();  // no DDS callback after this
}

void BridgeNode::start() {
  Impl& m = *impl_;
  if (m.running.exchange(true)) return;
  m.flush_timer = std::make_unique<asio::steady_timer>(m.server.get_io_service());
  m.server.start_accept();
  m.armFlushTimer();
  m.thread = std::thread([&m] {
    try {
      m.server.run();
    } catch (const std::exception& e) {
      m.setFailure(std::string("WebSocket server: ") + e.what());
    }
  });
}

void BridgeNode::stop() {
  Impl& m = *impl_;
  if (!m.running.exchange(false)) return;
  asio::post(m.server.get_io_service(), [&m] {
    websocketpp::lib::error_code ec;
    m.server.stop_listening(ec);
    m.flush_timer->cancel();
    for (const auto& [hdl, id] : m.clients) {
      m.server.close(hdl, websocketpp::close::status::going_away, "trustfly-bridge stopping", ec);
    }
  });
  // Let the close frames go out, then end the loop whatever a client does.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (std::chrono::steady_clock::now() < deadline && m.core->counters().clients_connected > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  m.server.stop();
  if (m.thread.joinable()) m.thread.join();
}

bool BridgeNode::failed() const {
  std::lock_guard<std::mutex> lock(impl_->failure_mutex);
  return !impl_->failure.empty();
}

std::string BridgeNode::failure() const {
  std::lock_guard<std::mutex> lock(impl_->failure_mutex);
  return impl_->failure;
}

std::string BridgeNode::summary() const {
  const Impl& m = *impl_;
  return "trustfly-bridge: port=" + std::to_string(m.port) + " " + m.core->summary() +
         " frames_sent=" + std::to_string(m.frames_sent.load()) +
         " cmd_vel_written=" + std::to_string(m.cmd_vel_written.load()) +
         " cmd_vel_write_failed=" + std::to_string(m.cmd_vel_write_failed.load()) +
         " clock_malformed=" + std::to_string(m.clock_malformed.load()) +
         " handshakes_refused=" + std::to_string(m.handshakes_refused.load()) +
         " http_requests=" + std::to_string(m.http_requests.load()) +
         " http_not_found=" + std::to_string(m.http_not_found.load()) +
         " station=" + (m.options.station_dir.empty() ? "0" : "1");
}

dds::Participant& BridgeNode::participant() { return *impl_->participant; }

double BridgeNode::simTimeS() const {
  return impl_->have_clock.load() ? static_cast<double>(impl_->clock_ns.load()) / 1e9 : -1.0;
}

int BridgeNode::port() const { return impl_->port; }

std::string BridgeNode::url() const {
  return "ws://" + impl_->options.address + ":" + std::to_string(impl_->port);
}

std::string BridgeNode::stationUrl() const {
  if (impl_->options.station_dir.empty()) return "";
  return "http://" + impl_->options.address + ":" + std::to_string(impl_->port) + "/";
}

}  // namespace trustfly::bridge
