// Where people wait: each request's latency, and every error as text (never a blank page).
export class StatusLine {
  lastError = '';
  constructor(private latency: HTMLElement, private errors: HTMLElement) {}

  timed(what: string, ms: number) {
    this.latency.textContent = `${what}: ${ms.toFixed(1)} ms`;
  }

  busy(what: string) {
    this.latency.textContent = `${what}: waiting…`;
  }

  error(e: unknown) {
    const text = e instanceof Error ? e.message : String(e);
    this.lastError = text;
    const line = document.createElement('div');
    line.className = 'error';
    line.textContent = text;
    this.errors.prepend(line);
    while (this.errors.childElementCount > 4) this.errors.lastElementChild!.remove();
  }
}
