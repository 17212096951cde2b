/* A joint PD controller in C on the bridge's CAN frames (`legsim bridge`, frames of
 * `legsim export dbc`, src/legsim/app/bridge/frames.py) for the quadruped: 4 legs x 3 joints.
 *
 * Build against libzmq (Debian: libzmq3-dev):
 *     gcc -O2 -std=c11 -o bridge_pd_client examples/bridge_pd_client.c -lzmq
 * or against the libzmq that pyzmq ships (no headers needed: the few calls are declared below):
 *     LIB=$(python -c "import zmq, pathlib; print(next(pathlib.Path(zmq.__file__).parent.parent.glob('pyzmq.libs/libzmq*')))")
 *     gcc -O2 -std=c11 -o bridge_pd_client examples/bridge_pd_client.c "$LIB" -Wl,-rpath,"$(dirname "$LIB")"
 * Run:
 *     legsim bridge stand --endpoint tcp://127.0.0.1:5555 &
 *     ./bridge_pd_client tcp://127.0.0.1:5555
 *
 * Each tick: qd = (q - q_prev)/dt (q_prev = q at the first tick) and, per joint,
 *     tau = kp (q_ref - q) + kd (qd_ref - qd) + tau_ff
 * with the default scenario's gains (kp 80, 80, 60 N m/rad; kd 2, 2, 1 N m s/rad per abad, hip, knee).
 * Frames on the wire: a 4-byte big-endian id, then the data; value signals are little-endian
 * IEEE doubles, the tick a little-endian uint32.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* the libzmq calls used (zmq.h's declarations and constants) */
void *zmq_ctx_new(void);
int zmq_ctx_term(void *context);
void *zmq_socket(void *context, int type);
int zmq_close(void *socket);
int zmq_connect(void *socket, const char *endpoint);
int zmq_setsockopt(void *socket, int option, const void *value, size_t length);
int zmq_getsockopt(void *socket, int option, void *value, size_t *length);
int zmq_send(void *socket, const void *buffer, size_t length, int flags);
int zmq_recv(void *socket, void *buffer, size_t length, int flags);
#define ZMQ_PAIR 0
#define ZMQ_SNDMORE 2
#define ZMQ_RCVMORE 13
#define ZMQ_LINGER 17

enum { LEGS = 4, KINDS = 3, JOINTS = LEGS * KINDS, MAX_FRAME = 4 + 64 };
enum { TICK_ID = 0x100, STATE_ID = 0x110, REF_ID = 0x120, RATE_ID = 0x130, FF_ID = 0x140,
       COMMAND_TICK_ID = 0x200, COMMAND_ID = 0x210 };
static const double KP[KINDS] = {80.0, 80.0, 60.0}, KD[KINDS] = {2.0, 2.0, 1.0};
static const double INV_DT = 1.0 / 0.001; /* 1 / sim.control_dt [1/s] */

static uint32_t read_id(const unsigned char *frame) {
    return (uint32_t)frame[0] << 24 | (uint32_t)frame[1] << 16 | (uint32_t)frame[2] << 8 | frame[3];
}

static void write_id(unsigned char *frame, uint32_t id) {
    frame[0] = id >> 24; frame[1] = id >> 16; frame[2] = id >> 8; frame[3] = id;
}

static double read_double(const unsigned char *data) { /* little-endian IEEE double */
    uint64_t bits = 0;
    for (int b = 7; b >= 0; --b) bits = bits << 8 | data[b];
    double value;
    memcpy(&value, &bits, sizeof value);
    return value;
}

static void write_double(unsigned char *data, double value) {
    uint64_t bits;
    memcpy(&bits, &value, sizeof bits);
    for (int b = 0; b < 8; ++b) data[b] = (unsigned char)(bits >> (8 * b));
}

/* Copy the 3 doubles of a leg frame into out[leg * KINDS ..]. */
static void read_leg(const unsigned char *data, double *out, int leg) {
    for (int k = 0; k < KINDS; ++k) out[leg * KINDS + k] = read_double(data + 8 * k);
}

int main(int argc, char **argv) {
    const char *endpoint = argc > 1 ? argv[1] : "tcp://127.0.0.1:5555";
    void *context = zmq_ctx_new(), *socket = zmq_socket(context, ZMQ_PAIR);
    int linger = 0;
    zmq_setsockopt(socket, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_connect(socket, endpoint) != 0) {
        fprintf(stderr, "bridge_pd_client: cannot connect to %s\n", endpoint);
        return 2;
    }
    zmq_send(socket, "HELLO", 5, 0);
    double q[JOINTS], q_ref[JOINTS], qd_ref[JOINTS], tau_ff[JOINTS], q_prev[JOINTS];
    int first = 1;
    long ticks = 0;
    for (;;) {
        uint32_t tick = 0;
        int more = 1, parts = 0, ended = 0;
        while (more) {
            unsigned char frame[MAX_FRAME];
            int n = zmq_recv(socket, frame, sizeof frame, 0);
            if (n < 0) return 1;
            if (parts++ == 0 && n == 3 && memcmp(frame, "END", 3) == 0) ended = 1;
            size_t size = sizeof more;
            zmq_getsockopt(socket, ZMQ_RCVMORE, &more, &size);
            if (ended || n < 4) continue;
            uint32_t id = read_id(frame);
            const unsigned char *data = frame + 4;
            if (id == TICK_ID) tick = (uint32_t)data[0] | (uint32_t)data[1] << 8 | (uint32_t)data[2] << 16 | (uint32_t)data[3] << 24;
            else if (id >= STATE_ID && id < STATE_ID + LEGS) read_leg(data, q, id - STATE_ID);
            else if (id >= REF_ID && id < REF_ID + LEGS) read_leg(data, q_ref, id - REF_ID);
            else if (id >= RATE_ID && id < RATE_ID + LEGS) read_leg(data, qd_ref, id - RATE_ID);
            else if (id >= FF_ID && id < FF_ID + LEGS) read_leg(data, tau_ff, id - FF_ID);
        }
        if (ended) break;
        unsigned char answer[4 + 8];
        write_id(answer, COMMAND_TICK_ID);
        memset(answer + 4, 0, 8);
        for (int b = 0; b < 4; ++b) answer[4 + b] = (unsigned char)(tick >> (8 * b));
        zmq_send(socket, answer, sizeof answer, ZMQ_SNDMORE);
        for (int leg = 0; leg < LEGS; ++leg) {
            unsigned char command[4 + 8 * KINDS];
            write_id(command, COMMAND_ID + leg);
            for (int k = 0; k < KINDS; ++k) {
                int j = leg * KINDS + k;
                double qd = first ? 0.0 : (q[j] - q_prev[j]) * INV_DT;
                double tau = KP[k] * (q_ref[j] - q[j]) + KD[k] * (qd_ref[j] - qd) + tau_ff[j];
                write_double(command + 4 + 8 * k, tau);
                q_prev[j] = q[j];
            }
            zmq_send(socket, command, sizeof command, leg + 1 < LEGS ? ZMQ_SNDMORE : 0);
        }
        first = 0;
        ++ticks;
    }
    fprintf(stderr, "bridge_pd_client: %ld ticks\n", ticks);
    zmq_close(socket);
    zmq_ctx_term(context);
    return 0;
}
