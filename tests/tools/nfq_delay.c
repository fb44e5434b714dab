/* nfq_delay: hold every packet of an NFQUEUE queue for a fixed time, then accept it - the
 * "added delay" half of a netem that this kernel lacks (tests/system/faults, docs/reliability.md).
 *
 *   nfq_delay --queue N --delay-ms D [--stats PATH]
 *
 * Packets reach it through `iptables ... -j NFQUEUE --queue-num N --queue-bypass` (with bypass the
 * kernel accepts packets while no program listens, so a crashed delayer never blackholes a link).
 * Only packet metadata is copied to user space; verdicts go out in arrival order once each packet
 * is D ms old, so the order on the link is kept. With --stats, a JSON line
 * {"queued": n, "released": n, "max_held": n, "delay_ms": D} is rewritten (atomically) every
 * 200 ms and on SIGINT / SIGTERM, which end the program (exit 0). Needs root (CAP_NET_ADMIN) in
 * the network namespace of the queue. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <linux/netfilter.h>
#include <libnetfilter_queue/libnetfilter_queue.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define RING 65536 /* packets held at most (the kernel queue is sized to match) */

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int s) { (void)s; stop_requested = 1; }

static uint32_t ids[RING];
static double due[RING];
static size_t head = 0, count = 0;
static uint64_t queued = 0, released = 0, max_held = 0, overflow = 0;
static double delay_s = 0.05;

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int on_packet(struct nfq_q_handle *qh, struct nfgenmsg *msg, struct nfq_data *nfa,
                     void *data) {
  (void)msg;
  (void)data;
  struct nfqnl_msg_packet_hdr *ph = nfq_get_msg_packet_hdr(nfa);
  if (ph == NULL) return 0;
  uint32_t id = ntohl(ph->packet_id);
  ++queued;
  if (count == RING) { /* full: let it through undelayed rather than drop it */
    ++overflow;
    ++released;
    return nfq_set_verdict(qh, id, NF_ACCEPT, 0, NULL);
  }
  size_t tail = (head + count) % RING;
  ids[tail] = id;
  due[tail] = now_s() + delay_s;
  ++count;
  if (count > max_held) max_held = count;
  return 0;
}

static void write_stats(const char *path, int delay_ms) {
  if (path == NULL) return;
  char tmp[4096];
  snprintf(tmp, sizeof(tmp), "%s.tmp", path);
  FILE *f = fopen(tmp, "w");
  if (f == NULL) return;
  fprintf(f,
          "{\"queued\": %llu, \"released\": %llu, \"max_held\": %llu, \"overflow\": %llu, "
          "\"delay_ms\": %d}\n",
          (unsigned long long)queued, (unsigned long long)released, (unsigned long long)max_held,
          (unsigned long long)overflow, delay_ms);
  fclose(f);
  rename(tmp, path);
}

int main(int argc, char **argv) {
  int queue = -1, delay_ms = -1;
  const char *stats = NULL;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--queue") == 0 && i + 1 < argc) {
      queue = atoi(argv[++i]);
    } else if (strcmp(argv[i], "--delay-ms") == 0 && i + 1 < argc) {
      delay_ms = atoi(argv[++i]);
    } else if (strcmp(argv[i], "--stats") == 0 && i + 1 < argc) {
      stats = argv[++i];
    } else {
      fprintf(stderr, "usage: nfq_delay --queue N --delay-ms D [--stats PATH]\n");
      return 2;
    }
  }
  if (queue < 0 || queue > 65535 || delay_ms < 0 || delay_ms > 10000) {
    fprintf(stderr, "nfq_delay: need --queue 0..65535 and --delay-ms 0..10000\n");
    return 2;
  }
  delay_s = delay_ms / 1000.0;
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  struct nfq_handle *h = nfq_open();
  if (h == NULL) {
    fprintf(stderr, "nfq_delay: nfq_open failed (root? nfnetlink_queue?): %s\n", strerror(errno));
    return 1;
  }
  struct nfq_q_handle *qh = nfq_create_queue(h, (uint16_t)queue, on_packet, NULL);
  if (qh == NULL) {
    fprintf(stderr, "nfq_delay: cannot bind queue %d: %s\n", queue, strerror(errno));
    nfq_close(h);
    return 1;
  }
  if (nfq_set_mode(qh, NFQNL_COPY_META, 0) < 0 || nfq_set_queue_maxlen(qh, RING) < 0) {
    fprintf(stderr, "nfq_delay: cannot configure queue %d\n", queue);
    return 1;
  }
  int fd = nfq_fd(h);
  /* Bursts of fragments of big samples: a large socket buffer keeps the kernel from dropping. */
  nfnl_rcvbufsiz(nfq_nfnlh(h), 64 * 1024 * 1024);
  printf("nfq_delay: queue %d, delay %d ms\n", queue, delay_ms);
  fflush(stdout);
  char buf[65536] __attribute__((aligned));
  double next_stats = now_s();
  while (!stop_requested) {
    double t = now_s();
    while (count > 0 && due[head] <= t) {
      nfq_set_verdict(qh, ids[head], NF_ACCEPT, 0, NULL);
      head = (head + 1) % RING;
      --count;
      ++released;
    }
    if (t >= next_stats) {
      write_stats(stats, delay_ms);
      next_stats = t + 0.2;
    }
    int timeout_ms = 200;
    if (count > 0) {
      double wait = due[head] - t;
      timeout_ms = wait <= 0 ? 0 : (int)(wait * 1000.0) + 1;
      if (timeout_ms > 200) timeout_ms = 200;
    }
    struct pollfd p = {fd, POLLIN, 0};
    int r = poll(&p, 1, timeout_ms);
    if (r > 0 && (p.revents & POLLIN)) {
      for (;;) {
        ssize_t n = recv(fd, buf, sizeof(buf), MSG_DONTWAIT);
        if (n <= 0) break; /* EAGAIN, or ENOBUFS (the kernel dropped notifications) */
        nfq_handle_packet(h, buf, (int)n);
      }
    }
  }
  /* Release what is still held, so the link is not left with stuck packets. */
  while (count > 0) {
    nfq_set_verdict(qh, ids[head], NF_ACCEPT, 0, NULL);
    head = (head + 1) % RING;
    --count;
    ++released;
  }
  write_stats(stats, delay_ms);
  nfq_destroy_queue(qh);
  nfq_close(h);
  return 0;
}
