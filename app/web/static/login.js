// The login page: the token is sent once (POST /login) and kept as an HttpOnly cookie.
"use strict";
async function login(token) {
  const r = await fetch("/login", { method: "POST", headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ token }), credentials: "same-origin" });
  if (r.ok) { location.replace("/"); return; }
  const e = document.getElementById("login-error");
  e.textContent = "That token is not right.";
  e.hidden = false;
}
document.getElementById("login").addEventListener("submit", (ev) => {
  ev.preventDefault();
  login(document.getElementById("token").value.trim());
});
// a link printed by `naomi web` carries the token after '#': never sent to the server in a URL
// (also when the link is pasted into a tab that already shows this page: only the hash changes)
function fromLink() {
  const m = location.hash.match(/token=([A-Za-z0-9_\-.~]+)/);
  if (m) { history.replaceState(null, "", location.pathname); login(m[1]); }
}
window.addEventListener("hashchange", fromLink);
fromLink();
