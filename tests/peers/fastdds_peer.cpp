// A ROS 2 peer on Fast DDS (Debian's libfastrtps-dev, the DDS behind rmw_fastrtps_cpp):
// publishes camera infos and detections under ROS 2's DDS type and topic names and
// receives kpe_node's encodings. It moves samples as ready CDR (encapsulation included):
// fastdds_frames.py makes them with Cyclone's Python serializer and checks what came back
// in f64, so the wire (discovery, QoS matching, reliability, type names) is Fast DDS's own.
//
// usage: fastdds_peer FRAMES_IN ENCODINGS_OUT N RATE_HZ TIMEOUT_S
//   FRAMES_IN: records of kind ('c' camera info, 'd' detections; 'C', 'D' their warm-up
//   frames), u32 LE length, CDR.
//   ENCODINGS_OUT: each received encoding as u32 LE length and CDR.
// Exit 0 once N encodings arrived, 1 otherwise.
//
// usage: fastdds_peer services REQUESTS_IN REPLIES_OUT TIMEOUT_S
//   Service calls as rmw_fastrtps_cpp makes them (fastdds_peer_services.hpp, fastdds_services.py).

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/config.h>

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using Bytes = std::vector<uint8_t>;

// A type whose samples are already CDR: only its name is the ROS 2 message's.
class RawCdr : public TopicDataType {
public:
    explicit RawCdr(const std::string& name) {
        setName(name.c_str());
        m_typeSize = 4 * 1024 * 1024;
        m_isGetKeyDefined = false;
    }
    bool serialize(void* data, SerializedPayload_t* payload) override {
        auto* b = static_cast<Bytes*>(data);
        if (b->size() > payload->max_size) return false;
        std::memcpy(payload->data, b->data(), b->size());
        payload->length = static_cast<uint32_t>(b->size());
        payload->encapsulation = CDR_LE;
        return true;
    }
    bool deserialize(SerializedPayload_t* payload, void* data) override {
        auto* b = static_cast<Bytes*>(data);
        b->assign(payload->data, payload->data + payload->length);
        return true;
    }
    std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
        return [data]() { return static_cast<uint32_t>(static_cast<Bytes*>(data)->size()); };
    }
    void* createData() override { return new Bytes(); }
    void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
    bool getKey(void*, InstanceHandle_t*, bool) override { return false; }
};

struct Record {
    char kind;
    Bytes cdr;
};

static bool read_records(const char* path, std::vector<Record>& out) {
    std::ifstream f(path, std::ios::binary);
    char kind;
    while (f.get(kind)) {
        uint8_t len[4];
        if (!f.read(reinterpret_cast<char*>(len), 4)) return false;
        uint32_t n = len[0] | len[1] << 8 | len[2] << 16 | uint32_t(len[3]) << 24;
        if (n > (64u << 20)) return false;
        Bytes b(n);
        if (!f.read(reinterpret_cast<char*>(b.data()), n)) return false;
        out.push_back({kind, std::move(b)});
    }
    return true;
}

// The header stamp's seconds of a CDR sample that starts with a std_msgs/Header (after the
// four bytes of encapsulation), little-endian as this peer's samples are.
static uint32_t stamp_sec(const Bytes& b) {
    return b[4] | b[5] << 8 | b[6] << 16 | uint32_t(b[7]) << 24;
}

static bool wait_for(const char* what, double secs, const std::function<bool()>& cond) {
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(secs);
    while (!cond()) {
        if (std::chrono::steady_clock::now() > end) {
            std::cout << "timed out waiting for " << what << std::endl;
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

// rmw_fastrtps_cpp's reliable profile for a writer or a reader: reliable, volatile, keep
// last `depth`.
template <class Qos>
static Qos reliable_keep_last(Qos q, int32_t depth) {
    q.reliability().kind = RELIABLE_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    return q;
}

static DomainParticipant* make_participant() {
    const char* dom = std::getenv("ROS_DOMAIN_ID");
    DomainParticipantQos pq;
    pq.name("fastdds_peer");
    return DomainParticipantFactory::get_instance()->create_participant(dom ? std::atoi(dom) : 0, pq);
}

#include "fastdds_peer_services.hpp"

static int run_frames(int argc, char** argv) {
    if (argc != 6) {
        std::cerr << "usage: fastdds_peer FRAMES_IN ENCODINGS_OUT N RATE_HZ TIMEOUT_S\n"
                     "       fastdds_peer services REQUESTS_IN REPLIES_OUT TIMEOUT_S\n";
        return 2;
    }
    std::vector<Record> records;
    if (!read_records(argv[1], records)) {
        std::cerr << "unreadable frames file " << argv[1] << "\n";
        return 2;
    }
    const size_t n = std::stoul(argv[3]);
    const double rate = std::stod(argv[4]), timeout = std::stod(argv[5]);
    std::cout << "peer: Fast DDS " << FASTRTPS_VERSION_STR << " (Debian's libfastrtps)" << std::endl;

    auto* dp = make_participant();
    if (!dp) return 1;
    TypeSupport info_t(new RawCdr("sensor_msgs::msg::dds_::CameraInfo_"));
    TypeSupport det_t(new RawCdr("vision_msgs::msg::dds_::Detection2DArray_"));
    TypeSupport enc_t(new RawCdr("kpe_msgs::msg::dds_::RoiEncodingArray_"));
    info_t.register_type(dp);
    det_t.register_type(dp);
    enc_t.register_type(dp);
    auto* info_topic = dp->create_topic("rt/camera/camera_info", info_t.get_type_name(), TOPIC_QOS_DEFAULT);
    auto* det_topic = dp->create_topic("rt/detections", det_t.get_type_name(), TOPIC_QOS_DEFAULT);
    auto* enc_topic = dp->create_topic("rt/kpe/encodings", enc_t.get_type_name(), TOPIC_QOS_DEFAULT);

    // rmw_fastrtps_cpp's reliable default: reliable, volatile, keep last (here 100).
    DataWriterQos wq = reliable_keep_last(DATAWRITER_QOS_DEFAULT, 100);
    auto* pub = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    auto* info_w = pub->create_datawriter(info_topic, wq);
    auto* det_w = pub->create_datawriter(det_topic, wq);
    DataReaderQos rq = DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    rq.history().kind = KEEP_ALL_HISTORY_QOS;
    rq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    auto* sub = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    auto* enc_r = sub->create_datareader(enc_topic, rq);
    if (!info_w || !det_w || !enc_r) return 1;

    auto matched = [&]() {
        PublicationMatchedStatus a, b;
        SubscriptionMatchedStatus c;
        info_w->get_publication_matched_status(a);
        det_w->get_publication_matched_status(b);
        enc_r->get_subscription_matched_status(c);
        return a.current_count > 0 && b.current_count > 0 && c.current_count > 0;
    };
    if (!wait_for("kpe_node's endpoints", 60, matched)) return 1;
    std::cout << "matched kpe_node" << std::endl;

    // Seeing the node's endpoints does not mean the node sees ours yet (discovery completes
    // per side), and a volatile writer owes a late reader nothing. So warm-up frames (kinds
    // 'C' and 'D', stamped before every checked frame, as the node encodes no frame older
    // than one it encoded) go out one by one until an encoding comes back; encodings of
    // warm-up stamps are not written out.
    uint32_t first_sec = UINT32_MAX;
    for (auto& r : records)
        if (r.kind == 'd' && r.cdr.size() >= 8) first_sec = std::min(first_sec, stamp_sec(r.cdr));
    std::ofstream out(argv[2], std::ios::binary);
    size_t got = 0, warm_got = 0;
    auto drain = [&]() {
        Bytes b;
        SampleInfo si;
        while (enc_r->take_next_sample(&b, &si) == ReturnCode_t::RETCODE_OK) {
            if (!si.valid_data) continue;
            if (b.size() >= 8 && stamp_sec(b) < first_sec) {
                ++warm_got;
                continue;
            }
            uint32_t len = static_cast<uint32_t>(b.size());
            uint8_t h[4] = {uint8_t(len), uint8_t(len >> 8), uint8_t(len >> 16), uint8_t(len >> 24)};
            out.write(reinterpret_cast<char*>(h), 4);
            out.write(reinterpret_cast<const char*>(b.data()), len);
            ++got;
        }
    };
    size_t warm_sent = 0;
    for (auto& r : records) {
        if (r.kind != 'C' && r.kind != 'D') continue;
        Bytes b = r.cdr;
        (r.kind == 'C' ? info_w : det_w)->write(&b);
        if (r.kind == 'D') {
            ++warm_sent;
            for (int i = 0; i < 10 && warm_got == 0; ++i) {
                std::this_thread::sleep_for(std::chrono::milliseconds(20));
                drain();
            }
            if (warm_got > 0) break;
        }
    }
    if (warm_got == 0) {
        std::cout << "no encoding came back for " << warm_sent << " warm-up frames" << std::endl;
        return 1;
    }
    std::cout << "warm-up: an encoding came back after " << warm_sent << " frames" << std::endl;

    size_t frame = 0;
    for (auto& r : records) {
        if (r.kind != 'c' && r.kind != 'd') continue;
        Bytes b = r.cdr;
        if ((r.kind == 'c' ? info_w : det_w)->write(&b) != true) {
            std::cout << "write failed" << std::endl;
            return 1;
        }
        if (r.kind == 'd') {
            ++frame;
            drain();
            std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / rate));
        }
    }
    std::cout << "sent " << frame << " frames" << std::endl;
    wait_for("every encoding", timeout, [&]() { drain(); return got >= n; });
    eprosima::fastrtps::Duration_t ack_wait(5, 0);
    info_w->wait_for_acknowledgments(ack_wait);
    det_w->wait_for_acknowledgments(ack_wait);
    out.flush();
    std::cout << "received " << got << " encodings" << std::endl;
    dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(dp);
    return got >= n ? 0 : 1;
}

int main(int argc, char** argv) {
    if (argc == 5 && std::string(argv[1]) == "services") return run_services(argv[2], argv[3], std::stod(argv[4]));
    return run_frames(argc, argv);
}
