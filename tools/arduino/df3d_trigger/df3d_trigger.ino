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
// Timing: Timer1 in CTC mode interrupts at twice the frame rate; each interrupt toggles the
// trigger pin, so the pulse is high for half a frame period and the rising edges (where the
// cameras expose) are exact to the crystal (50 ppm), independent of the serial traffic. The LED
// is switched in the same interrupt, on the rising edge of pulse `on`, so stimulation starts on a
// known frame.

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

ISR(TIMER1_COMPA_vect) {
  if (!g_running) return;
  if (!g_high) {
    if (g_pulses >= g_frames) {
      g_running = false;
      digitalWrite(kLedPin, LOW);
      return;
    }
    digitalWrite(kLedPin, (g_pulses >= g_led_on && g_pulses < g_led_off) ? HIGH : LOW);
    digitalWrite(kTriggerPin, HIGH);
    g_high = true;
    ++g_pulses;
  } else {
    digitalWrite(kTriggerPin, LOW);
    g_high = false;
  }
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
  TCCR1A = 0;
  TCCR1B = _BV(WGM12) | prescale_bits;  // CTC
  OCR1A = (unsigned int)(ticks + 0.5) - 1;
  TCNT1 = 0;
  TIMSK1 = _BV(OCIE1A);
  interrupts();
  return true;
}

void StopPulses() {
  noInterrupts();
  g_running = false;
  TIMSK1 = 0;
  interrupts();
  digitalWrite(kTriggerPin, LOW);
  digitalWrite(kLedPin, LOW);
  g_high = false;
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
    if (fps <= 0 || frames <= 0) {
      Serial.println("ERR START: fps and frames must be positive");
      return;
    }
    StopPulses();
    g_pulses = 0;
    g_frames = frames;
    g_led_on = atol(on_text);
    g_led_off = atol(off_text);
    if (!StartTimer(fps)) {
      Serial.println("ERR START: frame rate out of range (4 Hz - 100 kHz)");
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
