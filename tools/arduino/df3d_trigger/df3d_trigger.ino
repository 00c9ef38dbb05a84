// df3d trigger: camera trigger pulses at the frame rate and the stimulation LED, for
// `df3d capture --trigger arduino`. Arduino Uno / Nano / Leonardo (ATmega328P or 32U4, 16 MHz).
//
// Wiring (see ../README.md): pin 9 -> every camera's trigger input (Basler: Line1, opto-
// isolated, through the I/O cable), pin 10 -> the LED driver's TTL input, GND common.
//
// Line protocol, 115200 baud, lines end with '\n' (the host accepts "\r\n"):
//   HELLO                              -> DF3D-TRIGGER 1
//   START <fps> <frames> <on> <off>    -> OK <frames>; pulses 0..frames-1 at fps, the LED on for
//                                         pulses [on, off), then DONE <pulses>
//                                         while pulsing, STATUS <pulses> <led> once a second
//   STOP                               -> STOPPED <pulses>; pulses stop, LED off
//   anything else                      -> ERR <reason>
//
// Timing: Timer1 in CTC mode toggles the trigger pin (9 = OC1A) in hardware at twice the frame
// rate, so the pulse is high for half a frame period and the rising edges (where the cameras
// expose) are as exact as the crystal, whatever the serial traffic or other interrupts do. The
// compare interrupt that follows each toggle only counts: after a falling edge it sets the LED
// for the next pulse, half a period before that pulse's rising edge, so the LED is steady during
// every exposure and on for exactly the frames [on, off); after the last pulse it stops.

const int kTriggerPin = 9;
const int kLedPin = 10;
const long kBaud = 115200;
const char* kVersion = "1";

volatile long g_pulses = 0;    // rising edges sent
volatile long g_frames = 0;    // edges to send
volatile long g_led_on = 0;
volatile long g_led_off = 0;
volatile bool g_running = false;
volatile bool g_high = false;

char g_line[64];
int g_length = 0;
unsigned long g_last_status_ms = 0;
bool g_done_sent = true;

// Runs after each hardware toggle of pin 9.
ISR(TIMER1_COMPA_vect) {
  if (!g_high) {  // a rising edge: pulse g_pulses has started
    g_high = true;
    ++g_pulses;
    return;
  }
  g_high = false;  // a falling edge
  if (g_pulses >= g_frames) {
    TCCR1A = 0;  // pin 9 back to its port value (low)
    TIMSK1 = 0;
    g_running = false;
    digitalWrite(kLedPin, LOW);
    return;
  }
  digitalWrite(kLedPin, (g_pulses >= g_led_on && g_pulses < g_led_off) ? HIGH : LOW);
}

// Timer1 at 2 * fps: prescaler 8 (2 MHz) for rates of 16 Hz and up, 64 below.
bool StartTimer(double fps) {
  const double toggles = 2.0 * fps;
  unsigned int prescale_bits = _BV(CS11);  // 8
  double ticks = 16000000.0 / 8.0 / toggles;
  if (ticks > 65535.0) {
    prescale_bits = _BV(CS11) | _BV(CS10);  // 64
    ticks = 16000000.0 / 64.0 / toggles;
  }
  if (ticks < 10.0 || ticks > 65535.0) return false;
  noInterrupts();
  digitalWrite(kLedPin, (0 >= g_led_on && 0 < g_led_off) ? HIGH : LOW);  // for pulse 0
  TCCR1B = 0;
  TCNT1 = 0;
  OCR1A = (unsigned int)(ticks + 0.5) - 1;
  TCCR1A = _BV(COM1A0);                 // toggle OC1A (pin 9) on each compare match
  TCCR1B = _BV(WGM12) | prescale_bits;  // CTC, running
  TIFR1 = _BV(OCF1A);
  TIMSK1 = _BV(OCIE1A);
  interrupts();
  return true;
}

void StopPulses() {
  noInterrupts();
  g_running = false;
  TIMSK1 = 0;
  if (g_high && (TCCR1A & _BV(COM1A0))) TCCR1C = _BV(FOC1A);  // end a pulse in progress
  TCCR1A = 0;
  TCCR1B = 0;
  g_high = false;
  interrupts();
  digitalWrite(kTriggerPin, LOW);
  digitalWrite(kLedPin, LOW);
}

long Pulses() {
  noInterrupts();
  const long pulses = g_pulses;
  interrupts();
  return pulses;
}

void Handle(char* line) {
  char* command = strtok(line, " ");
  if (command == nullptr) return;
  if (strcmp(command, "HELLO") == 0) {
    Serial.print("DF3D-TRIGGER ");
    Serial.println(kVersion);
  } else if (strcmp(command, "START") == 0) {
    char* fps_text = strtok(nullptr, " ");
    char* frames_text = strtok(nullptr, " ");
    char* on_text = strtok(nullptr, " ");
    char* off_text = strtok(nullptr, " ");
    if (off_text == nullptr) {
      Serial.println("ERR START needs <fps> <frames> <led_on> <led_off>");
      return;
    }
    const double fps = atof(fps_text);
    const long frames = atol(frames_text);
    if (fps < 2.0 || fps > 10000.0 || frames <= 0) {
      Serial.println("ERR START: fps must be 2-10000 and frames positive");
      return;
    }
    StopPulses();
    g_pulses = 0;
    g_frames = frames;
    g_led_on = atol(on_text);
    g_led_off = atol(off_text);
    if (!StartTimer(fps)) {
      Serial.println("ERR START: frame rate out of range (2 Hz - 10 kHz)");
      return;
    }
    g_running = true;
    g_done_sent = false;
    g_last_status_ms = millis();
    Serial.print("OK ");
    Serial.println(frames);
  } else if (strcmp(command, "STOP") == 0) {
    StopPulses();
    g_done_sent = true;
    Serial.print("STOPPED ");
    Serial.println(Pulses());
  } else {
    Serial.println("ERR unknown command");
  }
}

void setup() {
  pinMode(kTriggerPin, OUTPUT);
  pinMode(kLedPin, OUTPUT);
  digitalWrite(kTriggerPin, LOW);
  digitalWrite(kLedPin, LOW);
  Serial.begin(kBaud);
}

void loop() {
  while (Serial.available() > 0) {
    const char c = (char)Serial.read();
    if (c == '\r') continue;
    if (c == '\n') {
      g_line[g_length] = '\0';
      Handle(g_line);
      g_length = 0;
    } else if (g_length < (int)sizeof(g_line) - 1) {
      g_line[g_length++] = c;
    }
  }
  if (!g_done_sent) {
    if (!g_running) {
      StopPulses();
      g_done_sent = true;
      Serial.print("DONE ");
      Serial.println(Pulses());
    } else if (millis() - g_last_status_ms >= 1000) {
      g_last_status_ms += 1000;
      Serial.print("STATUS ");
      Serial.print(Pulses());
      Serial.print(' ');
      Serial.println(digitalRead(kLedPin) == HIGH ? 1 : 0);
    }
  }
}
