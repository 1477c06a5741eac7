// Included by fastdds_peer.cpp: service calls as rmw_fastrtps_cpp makes them. Each request
// goes out on rq/kpe_encoder/<service>Request with its related sample identity naming the
// client's reply reader; the reply on rr/kpe_encoder/<service>Reply must carry, as its
// related sample identity, the request's sequence number and, as the GUID, the request's
// writer or the client's reply reader (rmw_fastrtps_cpp's client takes either). A probe record ('p') is sent again every 0.5 s until one probe is answered, so
// that the node's reply writer has surely matched our reader before the calls ('r'); a
// reply naming an earlier probe is dropped, one naming no request of ours is wrong.

#include <fastdds/rtps/common/WriteParams.h>

#include <map>
#include <memory>

struct Call {
    char kind;
    std::string service, req_type, reply_type;
    Bytes cdr;
};

static bool read_text(std::ifstream& f, std::string& out) {
    uint8_t n;
    if (!f.read(reinterpret_cast<char*>(&n), 1)) return false;
    out.resize(n);
    return n == 0 || static_cast<bool>(f.read(&out[0], n));
}

static bool read_calls(const char* path, std::vector<Call>& out) {
    std::ifstream f(path, std::ios::binary);
    char kind;
    while (f.get(kind)) {
        Call c{kind, {}, {}, {}, {}};
        uint8_t len[4];
        if (!read_text(f, c.service) || !read_text(f, c.req_type) || !read_text(f, c.reply_type)) return false;
        if (!f.read(reinterpret_cast<char*>(len), 4)) return false;
        uint32_t n = len[0] | len[1] << 8 | len[2] << 16 | uint32_t(len[3]) << 24;
        if (n > (1u << 20)) return false;
        c.cdr.resize(n);
        if (!f.read(reinterpret_cast<char*>(c.cdr.data()), n)) return false;
        out.push_back(std::move(c));
    }
    return true;
}

using eprosima::fastrtps::rtps::SampleIdentity;
using eprosima::fastrtps::rtps::WriteParams;

// One service's two endpoints, with rmw_fastrtps_cpp's service QoS: reliable, volatile,
// keep last 10 (a longer history for the reader: probes may be answered several times).
struct Client {
    DataWriter* w = nullptr;
    DataReader* r = nullptr;
};

static Client make_client(DomainParticipant* dp, Publisher* pub, Subscriber* sub, const Call& c) {
    TypeSupport req_t(new RawCdr(c.req_type)), rep_t(new RawCdr(c.reply_type));
    req_t.register_type(dp);
    rep_t.register_type(dp);
    auto* rq = dp->create_topic("rq/kpe_encoder/" + c.service + "Request", req_t.get_type_name(), TOPIC_QOS_DEFAULT);
    auto* rr = dp->create_topic("rr/kpe_encoder/" + c.service + "Reply", rep_t.get_type_name(), TOPIC_QOS_DEFAULT);
    DataWriterQos wq = reliable_keep_last(DATAWRITER_QOS_DEFAULT, 10);
    DataReaderQos rq_qos = reliable_keep_last(DATAREADER_QOS_DEFAULT, 100);
    Client cl;
    if (rq && rr) {
        cl.w = pub->create_datawriter(rq, wq);
        cl.r = sub->create_datareader(rr, rq_qos);
    }
    return cl;
}

static bool matched(const Client& c) {
    PublicationMatchedStatus a;
    SubscriptionMatchedStatus b;
    c.w->get_publication_matched_status(a);
    c.r->get_subscription_matched_status(b);
    return a.current_count > 0 && b.current_count > 0;
}

// Sends one request as rmw_fastrtps_cpp does; its identity, as Fast DDS assigned it.
static bool send_request(const Client& c, const Bytes& cdr, SampleIdentity& id) {
    WriteParams wp;
    wp.related_sample_identity().writer_guid(c.r->guid());
    Bytes b = cdr;
    if (!c.w->write(&b, wp)) return false;
    id = wp.sample_identity();
    return true;
}

enum class Reply { None, Wanted, Probe, Wrong };

// Whether a reply's related sample identity names `request`, as rmw_fastrtps_cpp's client
// decides it: the request's sequence number, and as the GUID the request's writer (older
// servers) or the client's reply reader (what the request's related sample identity gave).
static bool answers(const SampleIdentity& related, const SampleIdentity& request, const Client& c) {
    return related.sequence_number() == request.sequence_number() &&
           (related.writer_guid() == request.writer_guid() || related.writer_guid() == c.r->guid());
}

// Takes the next reply and says whom it answers: `want`, one of the probes, or no request
// this client sent (its CDR in `out`).
static Reply take_reply(const Client& c, const SampleIdentity& want, const std::vector<SampleIdentity>& probes,
                        Bytes& out) {
    Bytes b;
    SampleInfo si;
    while (c.r->take_next_sample(&b, &si) == ReturnCode_t::RETCODE_OK) {
        if (!si.valid_data) continue;
        out = b;
        if (answers(si.related_sample_identity, want, c)) return Reply::Wanted;
        for (auto& p : probes)
            if (answers(si.related_sample_identity, p, c)) return Reply::Probe;
        std::cout << "a reply names " << si.related_sample_identity.writer_guid() << " #"
                  << si.related_sample_identity.sequence_number() << ", not " << want.writer_guid() << " #"
                  << want.sequence_number() << std::endl;
        return Reply::Wrong;
    }
    return Reply::None;
}

static void write_reply(std::ofstream& out, bool good, const Bytes& b) {
    uint32_t len = static_cast<uint32_t>(b.size());
    uint8_t h[5] = {uint8_t(good ? 1 : 0), uint8_t(len), uint8_t(len >> 8), uint8_t(len >> 16), uint8_t(len >> 24)};
    out.write(reinterpret_cast<char*>(h), 5);
    out.write(reinterpret_cast<const char*>(b.data()), len);
}

static int run_services(const char* in_path, const char* out_path, double timeout) {
    std::vector<Call> calls;
    if (!read_calls(in_path, calls)) {
        std::cerr << "unreadable requests file " << in_path << "\n";
        return 2;
    }
    std::cout << "peer: Fast DDS " << FASTRTPS_VERSION_STR << " (Debian's libfastrtps)" << std::endl;
    auto* dp = make_participant();
    if (!dp) return 1;
    auto* pub = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    auto* sub = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    std::map<std::string, Client> clients;
    std::map<std::string, std::vector<SampleIdentity>> probes;
    std::ofstream out(out_path, std::ios::binary);
    size_t answered = 0, wrong_ids = 0;
    for (auto& c : calls) {
        auto it = clients.find(c.service);
        if (it == clients.end()) {
            Client cl = make_client(dp, pub, sub, c);
            if (!cl.w || !cl.r) return 1;
            it = clients.emplace(c.service, cl).first;
            if (!wait_for(("the " + c.service + " server").c_str(), timeout, [&]() { return matched(cl); })) return 1;
        }
        const Client& cl = it->second;
        auto& sent = probes[c.service];
        Bytes reply;
        SampleIdentity id;
        Reply r = Reply::None;
        if (c.kind == 'p') {
            // Probes, one every 0.5 s, until one is answered.
            auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
            while (r != Reply::Probe && r != Reply::Wrong && std::chrono::steady_clock::now() < end) {
                if (!send_request(cl, c.cdr, id)) return 1;
                sent.push_back(id);
                for (int i = 0; i < 25 && r != Reply::Probe && r != Reply::Wrong; ++i) {
                    std::this_thread::sleep_for(std::chrono::milliseconds(20));
                    r = take_reply(cl, SampleIdentity::unknown(), sent, reply);
                }
            }
            if (r != Reply::Probe) {
                std::cout << c.service << ": " << (r == Reply::Wrong ? "a reply named no request" : "no probe answered") << std::endl;
                return 1;
            }
            continue;
        }
        if (!send_request(cl, c.cdr, id)) return 1;
        auto answered_or_wrong = [&]() {
            do r = take_reply(cl, id, sent, reply);
            while (r == Reply::Probe);
            return r != Reply::None;
        };
        if (!wait_for((c.service + " reply").c_str(), timeout, answered_or_wrong)) return 1;
        write_reply(out, r == Reply::Wanted, reply);
        ++answered;
        wrong_ids += r == Reply::Wrong ? 1 : 0;
    }
    out.flush();
    std::cout << "answered " << answered << " calls, " << wrong_ids << " with a wrong related sample identity" << std::endl;
    dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(dp);
    return 0;
}
