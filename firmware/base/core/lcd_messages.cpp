// The message texts (kept in flash), padded to the LCD's width.
#include "lcd_messages.h"

#include "flash_text.h"

// Copy `text` (in flash) to `out` from column `at`, then pad with spaces to the width.
static void line(char out[LCD_WIDTH + 1], const char* text, uint8_t at = 0) {
  uint8_t i = at;
  for (char c; i < LCD_WIDTH && (c = flash_char(text + i - at)) != '\0'; ++i) out[i] = c;
  for (; i < LCD_WIDTH; ++i) out[i] = ' ';
  out[LCD_WIDTH] = '\0';
}

static void show(char lines[2][LCD_WIDTH + 1], const char* first, const char* second) {
  line(lines[0], first);
  line(lines[1], second);
}

bool lcd_message(int32_t id, char lines[2][LCD_WIDTH + 1]) {
  switch (id) {
    case LCD_CODE_OK: show(lines, FLASH_TEXT("Code OK!"), FLASH_TEXT("")); return true;
    case LCD_CODE_WRONG: show(lines, FLASH_TEXT("Code faux!"), FLASH_TEXT("")); return true;
    case LCD_ENTER_CODE: show(lines, FLASH_TEXT("Entrez le code"), FLASH_TEXT("")); return true;
    case LCD_READY: show(lines, FLASH_TEXT("Robot pret"), FLASH_TEXT("En attente...")); return true;
    case LCD_ENJOY: show(lines, FLASH_TEXT("Bon appetit !"), FLASH_TEXT("")); return true;
    case LCD_OBSTACLE: show(lines, FLASH_TEXT("Obstacle !"), FLASH_TEXT("")); return true;
    case LCD_BATTERY_LOW: show(lines, FLASH_TEXT("Batterie faible"), FLASH_TEXT("")); return true;
    default: break;
  }
  const int32_t stars = id - LCD_STARS_BASE;
  if (stars < 0 || stars > LCD_MAX_STARS) return false;
  const char* prefix = FLASH_TEXT("Code: ");
  line(lines[0], FLASH_TEXT("Entrez le code"));
  line(lines[1], prefix);
  for (uint8_t i = 0; i < stars; ++i) lines[1][6 + i] = '*';
  return true;
}

void lcd_imu_error(char lines[2][LCD_WIDTH + 1]) { show(lines, FLASH_TEXT("Erreur IMU"), FLASH_TEXT("Moteurs bloques")); }
