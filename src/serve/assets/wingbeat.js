// wingbeat serve: every element with a data-refresh address is replaced by what that address
// returns, every two seconds while the page is open (the sweeps table, a running sweep's
// figure and table). A failed refresh keeps what is shown.
(function () {
  var live = document.querySelectorAll("[data-refresh]");
  if (live.length === 0) {
    return;
  }
  function refresh(element) {
    fetch(element.getAttribute("data-refresh"), { credentials: "same-origin" })
      .then(function (response) { return response.ok ? response.text() : null; })
      .then(function (text) { if (text !== null) { element.innerHTML = text; } })
      .catch(function () {});
  }
  setInterval(function () { live.forEach(refresh); }, 2000);
})();
