// Runs the trigger sketch's firmware in simavr (an ATmega328P at 16 MHz, in real time), with its
// serial port on a pseudo-terminal, so that `df3d capture --port <pty>` talks to the real
// firmware without a board. On SIGTERM or SIGINT it writes every edge of the trigger pin (9 =
// PB1) and the LED pin (10 = PB2) to EDGES_FILE as "pin,level,microseconds" lines; it stops by
// itself after MAX_SECONDS (default 600).
//   simulate_sketch FIRMWARE.elf EDGES_FILE [MAX_SECONDS]     (prints "pty: <path>")
// Build: cc simulate_sketch.c $(pkg-config --cflags --libs simavr simavrparts) -lpthread -lutil
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "avr_ioport.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "uart_pty.h"

enum { kMaxEdges = 200000 };

typedef struct {
  int pin;
  int level;
  double us;
} Edge;

static avr_t* g_avr;  // the simulated MCU, for the pin callbacks
static Edge g_edges[kMaxEdges];
static int g_count;
static volatile sig_atomic_t g_stop;

static void OnStop(int signal_number) {
  (void)signal_number;
  g_stop = 1;
}

static void OnPin(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  if (g_count >= kMaxEdges) return;
  g_edges[g_count].pin = (int)(intptr_t)param;
  g_edges[g_count].level = value ? 1 : 0;
  g_edges[g_count].us = (double)g_avr->cycle * 1e6 / (double)g_avr->frequency;
  ++g_count;
}

static double WallSeconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    fprintf(stderr, "usage: %s FIRMWARE.elf EDGES_FILE [MAX_SECONDS]\n", argv[0]);
    return 2;
  }
  const double max_seconds = argc == 4 ? atof(argv[3]) : 600.0;
  elf_firmware_t firmware;
  memset(&firmware, 0, sizeof firmware);
  if (elf_read_firmware(argv[1], &firmware) != 0) {
    fprintf(stderr, "%s: cannot read the firmware\n", argv[1]);
    return 2;
  }
  g_avr = avr_make_mcu_by_name("atmega328p");
  if (g_avr == NULL) return 1;
  avr_init(g_avr);
  firmware.frequency = 16000000;
  avr_load_firmware(g_avr, &firmware);
  g_avr->log = LOG_NONE;

  uart_pty_t uart;
  uart_pty_init(g_avr, &uart);
  uart_pty_connect(&uart, '0');
  printf("pty: %s\n", uart.pty.slavename);
  fflush(stdout);
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), OnPin, (void*)(intptr_t)9);
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 2), OnPin, (void*)(intptr_t)10);
  signal(SIGTERM, OnStop);
  signal(SIGINT, OnStop);
  // A parent may have blocked them (the mask is inherited): take them in regardless.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  sigprocmask(SIG_UNBLOCK, &stop_signals, NULL);

  // Run, holding simulated time to the wall clock (checked every simulated millisecond).
  const double start = WallSeconds();
  avr_cycle_count_t next_check = 0;
  while (!g_stop && (double)g_avr->cycle / 16e6 < max_seconds) {
    const int state = avr_run(g_avr);
    if (state == cpu_Done || state == cpu_Crashed) break;
    if (g_avr->cycle >= next_check) {
      next_check = g_avr->cycle + 16000;
      const double ahead = (double)g_avr->cycle / 16e6 - (WallSeconds() - start);
      if (ahead > 0.002) usleep((useconds_t)(ahead * 1e6));
    }
  }
  FILE* out = fopen(argv[2], "w");
  if (out == NULL) return 1;
  for (int i = 0; i < g_count; ++i) fprintf(out, "%d,%d,%.1f\n", g_edges[i].pin, g_edges[i].level, g_edges[i].us);
  fclose(out);
  // Not uart_pty_stop(): its thread may wait on a pty nobody holds any more; the process ends it.
  return 0;
}
