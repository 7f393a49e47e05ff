// Replay, slider answers and a check that every question is answered before going on.
document.addEventListener("DOMContentLoaded", () => {
  const video = document.getElementById("stimulus");
  const replay = document.getElementById("replay");
  if (video && replay) {
    replay.addEventListener("click", () => {
      video.currentTime = 0;
      video.play().catch(() => {});
    });
  }
  const form = document.getElementById("answers");
  if (!form) return;
  for (const range of form.querySelectorAll("input[type=range]")) {
    const hidden = form.querySelector(`input[type=hidden][name="${range.dataset.name}"]`);
    const mark = () => {
      hidden.value = range.value;
      range.classList.remove("untouched");
    };
    range.addEventListener("input", mark);
    range.addEventListener("change", mark);
  }
  form.addEventListener("submit", (event) => {
    const open = [...form.querySelectorAll("input[type=hidden]")].filter((h) => h.value === "");
    const hint = document.getElementById("hint");
    if (open.length) {
      event.preventDefault();
      hint.hidden = false;
      return;
    }
    const button = document.getElementById("next");
    setTimeout(() => { button.disabled = true; }, 0);  // one submission per click
  });
});
